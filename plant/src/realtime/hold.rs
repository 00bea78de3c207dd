//! What the drive holds between commands: the last command that reached it, the mean of the
//! recent ones (the hold-mean safe torque), and the run of missed answers that puts it in its
//! safe state. Pure: the real-time loop and the bench's in-process reference run the same code,
//! which is what lets a lock-step run with missed answers (an injected input stall) be compared
//! bit for bit.

use super::SafeTorque;
use crate::faults::Missing;

/// Misses in a row after which the safe torque is held, unless `--safe-after-misses` says.
pub const DEFAULT_SAFE_AFTER_MISSES: u64 = 10;

/// The drive's hold.
#[derive(Debug, Clone)]
pub struct DriveHold {
    /// The last command applied, N·m.
    torque_nm: f64,
    /// The mean of the commands, over about 0.25 s, N·m.
    command_mean_nm: f64,
    mean_alpha: f64,
    misses_in_row: u64,
    safe: SafeTorque,
    safe_after_misses: u64,
}

impl DriveHold {
    /// A drive holding 0 N·m, ticking every `dt` s, that holds `safe` after `safe_after_misses`
    /// misses in a row (at least 1).
    pub fn new(dt: f64, safe: SafeTorque, safe_after_misses: u64) -> Self {
        Self {
            torque_nm: 0.0,
            command_mean_nm: 0.0,
            mean_alpha: (dt / 0.25).min(1.0),
            misses_in_row: 0,
            safe,
            safe_after_misses: safe_after_misses.max(1),
        }
    }

    /// The answer due at this tick came on time.
    #[inline]
    pub fn answered(&mut self) {
        self.misses_in_row = 0;
    }

    /// The answer due at this tick missed: whether this miss begins an outage (the safe torque
    /// is held from this tick on).
    #[inline]
    pub fn missed(&mut self) -> bool {
        self.misses_in_row += 1;
        self.misses_in_row == self.safe_after_misses
    }

    /// The misses in a row, this one included.
    #[inline]
    pub fn misses_in_row(&self) -> u64 {
        self.misses_in_row
    }

    /// What reached the drive at this tick (after the injected faults' path, if any): a command's
    /// torque, or none, when the drive holds the last or, with [`Missing::Zero`], goes to zero.
    #[inline]
    pub fn deliver(&mut self, delivered_nm: Option<f64>, missing: Missing) {
        match delivered_nm {
            Some(t) => {
                self.torque_nm = t;
                self.command_mean_nm += self.mean_alpha * (t - self.command_mean_nm);
            }
            None if missing == Missing::Zero => self.torque_nm = 0.0,
            None => {}
        }
    }

    /// The safe torque now: the fixed one, or the mean it would hold, N·m.
    pub fn safe_torque_nm(&self) -> f64 {
        match self.safe {
            SafeTorque::Fixed(t) => t,
            SafeTorque::HoldMean => self.command_mean_nm,
        }
    }

    /// From now on, holds `safe` (a live change).
    pub fn set_safe(&mut self, safe: SafeTorque) {
        self.safe = safe;
    }

    /// The demand applied at this tick, and whether it is the safe torque: at the first tick
    /// (`due` false: no answer is due yet) and in an outage.
    #[inline]
    pub fn demand(&self, due: bool) -> (f64, bool) {
        if !due || self.misses_in_row >= self.safe_after_misses {
            (self.safe_torque_nm(), true)
        } else {
            (self.torque_nm, false)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn misses_hold_the_last_command_then_the_mean_until_an_answer_comes() {
        let mut h = DriveHold::new(0.25, SafeTorque::HoldMean, 3);
        assert_eq!(h.demand(false), (0.0, true), "the first tick holds the safe torque");
        h.answered();
        h.deliver(Some(2.0), Missing::Hold);
        assert_eq!(h.demand(true), (2.0, false));
        assert!(!h.missed() && !h.missed());
        h.deliver(None, Missing::Hold);
        assert_eq!(h.demand(true), (2.0, false), "held through two misses");
        assert!(h.missed(), "the third miss begins the outage");
        assert_eq!(h.demand(true), (2.0, true), "the mean (alpha 1 here) is the safe torque");
        assert!(!h.missed(), "an outage begins once");
        h.answered();
        h.deliver(Some(1.0), Missing::Zero);
        assert_eq!(h.demand(true), (1.0, false));
        h.deliver(None, Missing::Zero);
        assert_eq!(h.demand(true), (0.0, false));
        let fixed = DriveHold::new(1e-4, SafeTorque::Fixed(-0.5), 0);
        assert_eq!(fixed.demand(false), (-0.5, true));
    }
}
