//! The excitation timeline's changes as the loop applies them: each logged with the tick it
//! took effect at (the plant's summary `timeline`). Preallocated: a tick allocates nothing.

use bridge::summary::TimelineChange;

use crate::Excitation;

/// The changes still to come and those taken.
pub(super) struct ChangeLog {
    /// Each change's first tick, in order.
    starts: Vec<u64>,
    next: usize,
    /// The changes taken, their names filled in.
    pub taken: Vec<TimelineChange>,
}

impl ChangeLog {
    /// The log of `excitation`'s timeline (empty for any other excitation).
    pub fn new(excitation: &Excitation) -> Self {
        let (starts, taken) = match excitation {
            Excitation::Timeline { segments, names } => {
                let starts: Vec<u64> = segments.iter().skip(1).map(|s| s.start_tick).collect();
                let mut taken = Vec::with_capacity(starts.len());
                // The names are moved in now, so that taking a change copies none.
                taken.extend(names.iter().enumerate().map(|(i, name)| TimelineChange {
                    change: i + 1,
                    name: name.clone(),
                    tick: 0,
                    at_s: 0.0,
                }));
                (starts, taken)
            }
            _ => (Vec::new(), Vec::new()),
        };
        Self { starts, next: 0, taken }
    }

    /// Tick `k`, whose step starts at `t0_s`: the changes starting at it are taken. Returns
    /// their places in the file, from 1.
    #[inline]
    pub fn tick(&mut self, k: u64, t0_s: f64) -> std::ops::Range<u64> {
        let first = self.next;
        while self.next < self.starts.len() && self.starts[self.next] <= k {
            if let Some(c) = self.taken.get_mut(self.next) {
                (c.tick, c.at_s) = (k, t0_s);
            }
            self.next += 1;
        }
        first as u64 + 1..self.next as u64 + 1
    }

    /// The changes taken, moved out (those past the run's end are left out).
    pub fn take(&mut self) -> Vec<TimelineChange> {
        self.taken.truncate(self.next);
        std::mem::take(&mut self.taken)
    }
}
