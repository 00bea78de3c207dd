//! Sequence numbers a peer sends, tracked: gaps (losses), repeats, restarts and implausible
//! jumps. Every process that receives numbered messages (the plant's commands, the controller's
//! and viz's samples) keeps its books with this one tracker, so that a number a peer sends can
//! never overflow an addition or silently become a huge loss.

/// What one received sequence number means, relative to the last one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// The first number seen since the tracker started or was reset; `skipped` numbers came
    /// before it (0 when it is 0).
    First {
        /// Numbers before this one, never received.
        skipped: u64,
    },
    /// The next number: last + 1.
    Next,
    /// Ahead of the next by `missing` numbers (lost on the way).
    Gap {
        /// Numbers between the last and this one, never received.
        missing: u64,
    },
    /// The same number as the last.
    Repeat,
    /// Lower than the last: the sender started counting again (a restarted peer); `skipped`
    /// numbers of its new count came before this one.
    Restart {
        /// Numbers of the new count before this one.
        skipped: u64,
    },
    /// Further ahead than any plausible loss (more than the tracker's `max_gap`): not counted as
    /// lost; the tracker starts over from this number.
    Jump {
        /// The last number before the jump.
        from: u64,
    },
}

/// Tracks one stream of sequence numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SequenceTracker {
    last: Option<u64>,
    max_gap: u64,
}

impl SequenceTracker {
    /// Most numbers a gap may hide before it counts as a [`Step::Jump`] (an hour at 100 kHz).
    pub const DEFAULT_MAX_GAP: u64 = 360_000_000;

    /// A tracker that has seen nothing, with [`Self::DEFAULT_MAX_GAP`].
    pub const fn new() -> Self {
        Self { last: None, max_gap: Self::DEFAULT_MAX_GAP }
    }

    /// The last number seen, if any since the start or the last reset.
    pub fn last(&self) -> Option<u64> {
        self.last
    }

    /// Forgets the last number: the next one is a [`Step::First`].
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Takes one received number.
    #[inline]
    pub fn observe(&mut self, seq: u64) -> Step {
        let step = match self.last {
            None => Step::First { skipped: self.plausible(seq).unwrap_or(0) },
            Some(last) if seq == last => Step::Repeat,
            Some(last) if seq < last => Step::Restart { skipped: self.plausible(seq).unwrap_or(0) },
            // seq > last, so seq - last - 1 cannot underflow.
            Some(last) => match seq - last - 1 {
                0 => Step::Next,
                missing if missing <= self.max_gap => Step::Gap { missing },
                _ => Step::Jump { from: last },
            },
        };
        self.last = Some(seq);
        step
    }

    /// A sender's end marker that says `count` numbers were sent (0 to count - 1): how many of
    /// them after the last one seen were never received (all of them when none was seen, within
    /// the plausible). Resets the tracker.
    pub fn end(&mut self, count: u64) -> u64 {
        let missing = match self.last.take() {
            Some(last) => count.saturating_sub(last).saturating_sub(1),
            None => count,
        };
        self.plausible(missing).unwrap_or(0)
    }

    fn plausible(&self, n: u64) -> Option<u64> {
        (n <= self.max_gap).then_some(n)
    }
}

impl Default for SequenceTracker {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_of_step_is_told_apart() {
        let mut t = SequenceTracker::new();
        assert_eq!(t.observe(3), Step::First { skipped: 3 });
        assert_eq!(t.observe(4), Step::Next);
        assert_eq!(t.observe(7), Step::Gap { missing: 2 });
        assert_eq!(t.observe(7), Step::Repeat);
        assert_eq!(t.observe(1), Step::Restart { skipped: 1 });
        assert_eq!(t.last(), Some(1));
        t.reset();
        assert_eq!(t.observe(0), Step::First { skipped: 0 });
    }

    #[test]
    fn numbers_at_the_edge_of_u64_neither_overflow_nor_count_as_losses() {
        let mut t = SequenceTracker::new();
        assert_eq!(t.observe(u64::MAX), Step::First { skipped: 0 });
        assert_eq!(t.observe(u64::MAX), Step::Repeat);
        assert_eq!(t.observe(0), Step::Restart { skipped: 0 });
        assert_eq!(t.observe(u64::MAX - 1), Step::Jump { from: 0 });
        assert_eq!(t.observe(u64::MAX), Step::Next);
        assert_eq!(t.end(u64::MAX), 0);
        assert_eq!(t.end(u64::MAX), 0, "an implausible count is not a loss");
    }

    #[test]
    fn the_end_marker_counts_the_tail() {
        let mut t = SequenceTracker::new();
        t.observe(0);
        t.observe(1);
        assert_eq!(t.end(5), 3); // 2, 3 and 4 never came
        assert_eq!(t.last(), None);
        assert_eq!(t.end(5), 5); // nothing seen of that run
        t.observe(4);
        assert_eq!(t.end(5), 0);
        t.observe(9);
        assert_eq!(t.end(5), 0, "a marker below the last number seen");
    }
}
