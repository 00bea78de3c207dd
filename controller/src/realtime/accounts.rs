//! The controller's accounts of one run: the samples received, lost, skipped and repeated, the
//! commands sent, the plant runs seen.

use bridge_runtime::sequence::{SequenceTracker, Step};

/// The controller's accounts of the samples it received and the commands it sent.
#[derive(Default)]
pub(super) struct SampleAccounts {
    pub(super) received: u64,
    pub(super) lost: u64,
    pub(super) before_join: u64,
    pub(super) skipped: u64,
    /// Samples that repeated the last one's number (never answered twice).
    pub(super) duplicates: u64,
    pub(super) sent: u64,
    /// Commands sent in this plant run: the next command's `seq` (each run counts from 0, so a
    /// controller that outlives a plant gives the next one a clean account).
    pub(super) run_sent: u64,
    pub(super) limited: u64,
    pub(super) plant_runs: u64,
    pub(super) end_markers: u64,
    pub(super) plant_losses: u64,
    pub(super) samples: SequenceTracker,
    /// This controller answered the plant's handshake, so it was there from sample 0 on.
    pub(super) handshaken: bool,
}

impl SampleAccounts {
    /// Accounts one received sample's sequence number: `false` for a repeat of the last one,
    /// which is not answered again.
    pub(super) fn sequence(&mut self, seq: u64) -> bool {
        match self.samples.observe(seq) {
            Step::First { skipped } => {
                self.plant_runs += 1;
                // Joined during the run, or there from the start and the first ones overflowed.
                if std::mem::take(&mut self.handshaken) {
                    self.lost += skipped;
                } else {
                    self.before_join += skipped;
                }
            }
            Step::Gap { missing } => self.lost += missing,
            // A new plant run (the plant restarted and counts from 0 again).
            Step::Restart { skipped } => {
                self.plant_runs += 1;
                self.before_join += skipped;
            }
            // A new run starts with a handshake, which resets the tracker: the same number
            // again is the same sample again.
            Step::Repeat => {
                self.duplicates += 1;
                return false;
            }
            Step::Next | Step::Jump { .. } => {}
        }
        true
    }

    /// The plant's end-of-run marker, whose `seq` is the number of samples of its run: the tail
    /// never received is lost (or, if nothing of the run was seen, was before this controller).
    pub(super) fn end_of_run(&mut self, count: u64) {
        let seen = self.samples.last().is_some();
        let missing = self.samples.end(count);
        if seen {
            self.lost += missing;
        } else {
            self.before_join += missing;
        }
        self.end_markers += 1;
    }
}
