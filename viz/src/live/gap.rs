//! The loop's idle gap, from the plant's schedule as its samples tell it: viz works only there.

/// The plant's schedule as its samples tell it (each is stamped with its scheduled time
/// t_k = t_0 + k·T), and the idle gap of each period: from [`Gap::OFFSET_NS`] after t_k (the
/// sample has been answered and the model stepped) to [`Gap::GUARD_NS`] before t_(k+1).
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct Gap {
    /// The newest sample: (seq, tick time, ns).
    anchor: Option<(u64, u64)>,
    period_ns: Option<u64>,
}

impl Gap {
    /// The gap starts this long after a tick: the round trip and the step take ~2 µs (p50).
    const OFFSET_NS: u64 = 5_000;
    /// ... and ends this long before the next one (waking the loop's process back takes a few µs).
    const GUARD_NS: u64 = 15_000;
    /// A gap shorter than this is not worth waking for.
    pub const MIN_NS: u64 = 10_000;

    pub fn observe(&mut self, seq: u64, tick_ns: u64) {
        self.period_ns = match self.anchor {
            Some((s0, t0)) if seq > s0 && tick_ns > t0 => Some((tick_ns - t0) / (seq - s0)),
            Some((s0, _)) if seq > s0 => self.period_ns,
            _ => None, // a new run, or the first sample
        };
        self.anchor = Some((seq, tick_ns));
    }

    /// The first gap that starts at least `after_ns` from `now_ns`: (start, end), ns. None where
    /// the stamps (a peer's) put it beyond the clock's range.
    pub fn next(&self, now_ns: u64, after_ns: u64) -> Option<(u64, u64)> {
        let ((_, t0), period) = (self.anchor?, self.period_ns?);
        if period < Self::OFFSET_NS + Self::GUARD_NS + Self::MIN_NS {
            return None; // above ~30 kHz, or lock-step (stamped as fast as it goes)
        }
        let target = now_ns.checked_add(after_ns)?;
        let k = target.saturating_sub(t0.checked_add(Self::OFFSET_NS)?).div_ceil(period);
        let tick = t0.checked_add(k.checked_mul(period)?)?;
        Some((tick.checked_add(Self::OFFSET_NS)?, tick.checked_add(period - Self::GUARD_NS)?))
    }
}

#[cfg(test)]
mod tests {
    use super::Gap;

    #[test]
    fn the_gap_follows_the_plants_schedule() {
        let mut gap = Gap::default();
        assert_eq!(gap.next(0, 0), None); // nothing seen yet
        // 10 kHz from t0 = 1 s: samples 5 and 7.
        gap.observe(5, 1_000_000_000 + 500_000);
        assert_eq!(gap.next(0, 0), None); // one sample gives no period
        gap.observe(7, 1_000_000_000 + 700_000);
        let now = 1_000_000_000 + 731_000; // inside tick 7's period, past its gap's start
        let (start, end) = gap.next(now, 0).unwrap();
        assert_eq!(start, 1_000_000_000 + 800_000 + Gap::OFFSET_NS); // tick 8's gap
        assert_eq!(end, 1_000_000_000 + 900_000 - Gap::GUARD_NS);
        let (later, _) = gap.next(now, 10_000_000).unwrap(); // 10 ms on: tick 108's gap
        assert_eq!(later, 1_000_000_000 + 10_800_000 + Gap::OFFSET_NS);
        // A new run (sequence restarts) forgets the period until it is seen again.
        gap.observe(0, 5_000_000_000);
        assert_eq!(gap.next(now, 0), None);
    }

    #[test]
    fn no_gap_where_the_period_is_too_short_or_in_lock_step() {
        let mut gap = Gap::default();
        gap.observe(0, 1_000_000);
        gap.observe(1, 1_010_000); // 100 kHz
        assert_eq!(gap.next(2_000_000, 0), None);
        let mut lockstep = Gap::default();
        lockstep.observe(0, 1_000_000);
        lockstep.observe(1, 1_002_000); // stamped as fast as it runs
        assert_eq!(lockstep.next(2_000_000, 0), None);
    }
}

#[cfg(test)]
mod properties {
    use super::Gap;

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(10_000),
            failure_persistence: None,
            ..Default::default()
        })]

        /// Issue #23: stamps of any value (a relay's peer sends them) give a gap inside one
        /// period after the time asked for, or none; never an overflow.
        #[test]
        fn any_stamps_give_a_gap_after_the_time_asked_or_none(
            stamps in proptest::collection::vec((0u64..=8, proptest::prelude::any::<u64>()), 1..16),
            now in proptest::prelude::any::<u64>(),
            after in 0u64..=u64::MAX / 2,
        ) {
            let mut gap = Gap::default();
            let mut seq = 0u64;
            for (step, tick) in stamps {
                seq = seq.saturating_add(step);
                gap.observe(seq, tick);
                if let Some((start, end)) = gap.next(now, after) {
                    proptest::prop_assert!(start < end && start >= now.saturating_add(after), "{start} {end}");
                }
            }
        }
    }
}
