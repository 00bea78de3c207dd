//! The per-tick log (`plant run --tick-log`): one word per tick, filled in the loop from a buffer
//! written before it, and written with its interval log after it.

use std::path::Path;
use std::time::Duration;

use bridge_runtime::files::{self, FileError};
use bridge_runtime::latency::LatencyHistogram;

/// The per-tick log in the run folder: one little-endian u32 per tick k, the round trip in ns of
/// the answer applied at tick k (to sample k-1; [`TICK_NONE`] when none was due, [`TICK_MISS`]
/// for a deadline miss). Written after the loop from a buffer filled before it.
pub const TICK_LOG: &str = "ticks.u32";
/// With the tick log: the round trips of the answers applied on time, one histogram per second
/// of the run (HdrHistogram's interval log).
pub const ROUND_TRIP_HLOG: &str = "plant_round_trip.hlog";
/// The most ticks the tick log holds (4 bytes each, preallocated): a longer run is refused.
pub const MAX_TICK_LOG: u64 = 1 << 27;
/// In the tick log: no answer was due (tick 0).
pub const TICK_NONE: u32 = 0;
/// In the tick log: the answer missed its deadline.
pub const TICK_MISS: u32 = u32::MAX;

/// The log's buffer: empty when not asked for.
pub(super) struct TickLog(Vec<u32>);

impl TickLog {
    /// A buffer for `ticks` ticks, filled with a non-zero word now (every page written, none
    /// left to fault in the loop); empty if `ticks` is `None`.
    pub fn new(ticks: Option<u64>) -> Self {
        Self(ticks.map_or_else(Vec::new, |n| vec![TICK_MISS; usize::try_from(n).unwrap_or(0)]))
    }

    /// Tick `k`'s word: `None` when no answer was due, else the round trip applied (`None` inner:
    /// a miss).
    #[inline]
    pub fn set(&mut self, k: u64, due: bool, round_trip_ns: Option<u32>) {
        if let Some(slot) = self.0.get_mut(k as usize) {
            *slot = match (due, round_trip_ns) {
                (false, _) => TICK_NONE,
                (true, None) => TICK_MISS,
                (true, Some(ns)) => ns.min(TICK_MISS - 1),
            };
        }
    }

    /// Writes the first `ticks` words and their interval log into `dir`.
    pub fn write(&self, dir: &Path, ticks: u64, period_ns: u64) -> Result<(), FileError> {
        let logged = &self.0[..(ticks as usize).min(self.0.len())];
        let bytes: Vec<u8> = logged.iter().flat_map(|w| w.to_le_bytes()).collect();
        files::write_atomic(&dir.join(TICK_LOG), &bytes)?;
        write_round_trip_hlog(&dir.join(ROUND_TRIP_HLOG), logged, period_ns)
    }
}

/// The tick log's on-time round trips as an interval log, a histogram per second.
fn write_round_trip_hlog(path: &Path, ticks: &[u32], period_ns: u64) -> Result<(), FileError> {
    let per_interval = (1_000_000_000 / period_ns.max(1)).max(1) as usize;
    let intervals: Vec<_> = ticks
        .chunks(per_interval)
        .enumerate()
        .map(|(i, chunk)| {
            let mut h = LatencyHistogram::new();
            chunk.iter().filter(|&&t| t != TICK_NONE && t != TICK_MISS).for_each(|&t| h.record(u64::from(t)));
            let start = Duration::from_nanos((i * per_interval) as u64 * period_ns);
            (start, Duration::from_nanos(chunk.len() as u64 * period_ns), h)
        })
        .collect();
    bridge_runtime::latency::write_hlog(
        path,
        "round trip of the commands applied on time, ns, a histogram per second (misses are in ticks.u32)",
        &intervals,
    )
}
