//! When samples come, on the controller's clock: the plant's period and the least transport
//! delay seen, learnt from the samples' stamps (which a peer may set to anything: the arithmetic
//! saturates).

use bridge::SensorSample;

/// A stamp as a signed count, saturating: a peer's stamp may be anything (a relay carries it).
fn signed(ns: u64) -> i64 {
    i64::try_from(ns).unwrap_or(i64::MAX)
}

/// When samples come: the plant's period and the least transport delay seen, on this clock.
#[derive(Default)]
pub(super) struct Timing {
    previous: Option<SensorSample>,
    period_ns: u64,
    least_offset_ns: Option<i64>,
}

impl Timing {
    /// Learns from a sample received at `rx`.
    pub(super) fn observe(&mut self, s: &SensorSample, rx: u64) {
        if let Some(p) = self.previous
            && s.seq > p.seq
        {
            self.period_ns = s.tick_time_ns.saturating_sub(p.tick_time_ns) / (s.seq - p.seq);
        }
        self.previous = Some(*s);
        let offset = signed(rx).saturating_sub(signed(s.tick_time_ns));
        self.least_offset_ns = Some(self.least_offset_ns.map_or(offset, |o| o.min(offset)));
    }

    /// When the next sample is due here: the plant's schedule (tick time + period) moved onto
    /// this clock by the least delay seen, so a late wake-up does not push the next one later
    /// (and no shared clock is assumed).
    pub(super) fn next_expected(&self) -> Option<u64> {
        match (self.previous, self.least_offset_ns) {
            (Some(p), Some(o)) if self.period_ns > 0 => {
                Some(signed(p.tick_time_ns).saturating_add(signed(self.period_ns)).saturating_add(o).max(0) as u64)
            }
            _ => None,
        }
    }

    /// Whether a sample received at `rx` came on schedule (within half a period), so no older
    /// one can be waiting behind it: it is answered at once, without draining the buffer first.
    pub(super) fn fresh(&self, s: &SensorSample, rx: u64) -> bool {
        match self.least_offset_ns {
            Some(o) if self.period_ns > 0 => {
                signed(rx).saturating_sub(signed(s.tick_time_ns)).saturating_sub(o) < signed(self.period_ns / 2)
            }
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_at_the_ends_of_their_range_do_not_overflow() {
        let mut t = Timing::default();
        for (seq, tick_time_ns) in [(0, 0), (1, 1 << 63), (2, u64::MAX), (3, 5)] {
            let s = SensorSample { seq, tick_time_ns, ..SensorSample::default() };
            t.observe(&s, u64::MAX - seq);
            let _ = (t.next_expected(), t.fresh(&s, 0), t.fresh(&s, u64::MAX));
        }
        let s = SensorSample { seq: 4, tick_time_ns: 1 << 63, ..SensorSample::default() };
        t.observe(&s, 0);
        assert!(t.next_expected().is_some());
    }
}
