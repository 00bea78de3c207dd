//! The machine's timing as the loop would see it: the bench's own pacing ([`bridge::pacing`]) in
//! a wait mode, pinned and prioritised as `hil run` would be, waking at every period of a rate
//! for a while, each wake's lateness recorded.

use bridge::clock;
use bridge::latency::LatencyHistogram;
use bridge::pacing::{DEFAULT_SPIN_MARGIN_NS, Pacer, WaitMode};
use bridge::rt::RtOptions;
use serde::{Deserialize, Serialize};

/// Wake-up latency over a probe, µs, and the share of periods it would have missed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Probe {
    /// Median lateness of a wake past its period's start, µs.
    pub p50_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
    /// 99.9th percentile, µs.
    pub p999_us: f64,
    /// The latest wake, µs.
    pub max_us: f64,
    /// Wakes later than a whole period (the tick's answer would be late) / periods.
    pub miss_share: f64,
    /// Periods probed.
    pub periods: u64,
    /// The wait mode probed.
    pub wait: String,
}

/// Wakes at each of `periods` periods of `period_ns` in `wait`, on a thread set up with `rt`
/// (its notes returned), and records how late each wake was.
pub fn probe(period_ns: u64, periods: u64, wait: WaitMode, rt: &RtOptions) -> (Probe, Vec<String>) {
    let rt = rt.clone();
    let run = move || {
        let notes = bridge::rt::apply(&rt);
        let pacer = Pacer { mode: wait, margin_ns: DEFAULT_SPIN_MARGIN_NS };
        let mut h = LatencyHistogram::new();
        let mut missed = 0u64;
        let t0 = clock::now_ns() + 10 * period_ns;
        for k in 0..periods {
            let t_k = t0 + k * period_ns;
            let mut now = clock::now_ns();
            while now < t_k {
                pacer.idle_towards(t_k, now);
                now = clock::now_ns();
            }
            let late = now - t_k;
            h.record(late);
            missed += u64::from(late > period_ns);
        }
        (h, missed, notes)
    };
    let (h, missed, notes) = std::thread::spawn(run).join().unwrap_or_else(|_| (LatencyHistogram::new(), 0, vec![]));
    let p = h.percentiles();
    let us = |ns: u64| ns as f64 * 1e-3;
    let probe = Probe {
        p50_us: us(p.p50),
        p99_us: us(p.p99),
        p999_us: us(p.p999),
        max_us: us(p.max),
        miss_share: missed as f64 / periods.max(1) as f64,
        periods,
        wait: wait.to_string(),
    };
    (probe, notes)
}
