//! The servo drive in current (torque) control: peak clipping and I²t fold-back to the
//! continuous rating, both reported.

use bridge::sensor_flags;

use crate::params::Drive as DriveParams;

/// The drive's state: an exponentially weighted mean of the squared torque.
#[derive(Debug, Clone)]
pub struct Drive {
    peak_nm: f64,
    continuous_nm: f64,
    time_constant_s: f64,
    mean_square_nm2: f64,
    folded_back: bool,
    /// The thermal filter's weight for the last tick length: (dt, 1 - e^(-dt/τ)).
    alpha: (f64, f64),
}

impl Drive {
    /// A cold drive.
    pub fn new(p: &DriveParams) -> Self {
        Self {
            peak_nm: p.peak_torque_nm,
            continuous_nm: p.continuous_torque_nm,
            time_constant_s: p.thermal_time_constant_s,
            mean_square_nm2: 0.0,
            folded_back: false,
            alpha: (f64::NAN, 0.0),
        }
    }

    /// Applies the limits to a demand held for `dt` seconds: returns the torque applied and the
    /// [`sensor_flags`] bits of the limits that acted. A non-finite demand gives zero torque.
    pub fn apply(&mut self, demand_nm: f64, dt: f64) -> (f64, u32) {
        let demand_nm = if demand_nm.is_finite() { demand_nm } else { 0.0 };
        let limit = if self.folded_back { self.continuous_nm } else { self.peak_nm };
        let applied = demand_nm.clamp(-limit, limit);
        let mut flags = 0;
        if demand_nm.abs() > limit {
            flags |= if self.folded_back { sensor_flags::CONTINUOUS_LIMIT } else { sensor_flags::PEAK_LIMIT };
        }
        if self.alpha.0 != dt {
            // The tick length rarely changes: its exponential is kept.
            self.alpha = (dt, -(-dt / self.time_constant_s).exp_m1());
        }
        let alpha = self.alpha.1;
        self.mean_square_nm2 += alpha * (applied * applied - self.mean_square_nm2);
        let c2 = self.continuous_nm * self.continuous_nm;
        // Hysteresis: fold back above the rating, recover once 10 % below it in mean square.
        if self.mean_square_nm2 > c2 {
            self.folded_back = true;
        } else if self.mean_square_nm2 < 0.9 * c2 {
            self.folded_back = false;
        }
        (applied, flags)
    }

    /// The RMS torque over the thermal time constant, N·m.
    pub fn rms_torque_nm(&self) -> f64 {
        self.mean_square_nm2.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clips_at_peak_and_folds_back_to_continuous() {
        let mut d = Drive::new(&DriveParams::default());
        let (t, f) = d.apply(10.0, 1e-4);
        assert_eq!(t, 6.0);
        assert_eq!(f, sensor_flags::PEAK_LIMIT);
        // 3 N·m held for a long time exceeds 2.1 N·m RMS: fold back.
        let mut last = (0.0, 0);
        for _ in 0..100_000 {
            last = d.apply(3.0, 1e-4);
        }
        assert_eq!(last, (2.1, sensor_flags::CONTINUOUS_LIMIT));
        // One tick above the rating before fold-back, then the RMS settles onto it.
        assert!((d.rms_torque_nm() - 2.1).abs() < 1e-3, "{}", d.rms_torque_nm());
        // Within the rating nothing acts.
        let mut d = Drive::new(&DriveParams::default());
        for _ in 0..100_000 {
            last = d.apply(2.0, 1e-4);
        }
        assert_eq!(last, (2.0, 0));
        assert_eq!(d.apply(f64::NAN, 1e-4).0, 0.0);
    }
}
