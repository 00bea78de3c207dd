//! What both sides know of the rig's servo drive: its torque ratings, and how much dynamic
//! torque they leave on top of a preload. The plant enforces them; a controller plans within them.

/// The drive's torque ratings, N·m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveRating {
    /// Peak torque (the drive clips there), N·m.
    pub peak_nm: f64,
    /// Continuous (RMS, thermal) torque, N·m.
    pub continuous_nm: f64,
}

impl DriveRating {
    /// The largest dynamic torque amplitude Ta the drive sustains on top of the preload
    /// `mean_nm` = T0: its peak (T0 + Ta <= peak) and its continuous rating
    /// (sqrt(T0² + Ta²/2) <= continuous), with 5 % margin, N·m.
    pub fn dynamic_capacity_nm(&self, mean_nm: f64) -> f64 {
        let t0 = mean_nm.abs();
        let peak = self.peak_nm - t0;
        let rms = (2.0 * (self.continuous_nm.powi(2) - t0 * t0)).max(0.0).sqrt();
        0.95 * peak.min(rms).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tighter_rating_decides() {
        let d = DriveRating { peak_nm: 6.0, continuous_nm: 2.1 };
        // sqrt(2·(2.1² − 1)) = 2.612 < 6 − 1: the continuous rating decides.
        assert!((d.dynamic_capacity_nm(1.0) - 0.95 * 2.6115).abs() < 1e-3);
        assert_eq!(d.dynamic_capacity_nm(3.0), 0.0);
        let peaky = DriveRating { peak_nm: 1.5, continuous_nm: 2.1 };
        assert!((peaky.dynamic_capacity_nm(1.0) - 0.475).abs() < 1e-12);
    }
}
