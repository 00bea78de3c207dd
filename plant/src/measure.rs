//! The paper's measures of transmitted force (Section 5): apparent stiffness from the RMS of the
//! load cell force and from its fundamental, over whole periods of the excitation.

use std::f64::consts::TAU;

use serde::Serialize;

/// Accumulates a force signal sampled at a fixed rate over a window, for its mean, RMS and
/// single-bin DFT at the excitation frequency. No allocation.
#[derive(Debug, Clone)]
pub struct Harmonic {
    omega: f64,
    n: u64,
    sum: f64,
    sum_sq: f64,
    sum_sin: f64,
    sum_cos: f64,
}

/// What a [`Harmonic`] window gives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HarmonicSummary {
    /// Number of samples.
    pub samples: u64,
    /// Mean, in the signal's unit.
    pub mean: f64,
    /// RMS of the signal minus its mean.
    pub rms: f64,
    /// Amplitude of the fundamental (peak, not RMS).
    pub fundamental_amplitude: f64,
    /// Phase φ of the fundamental as amplitude·sin(ωt + φ), rad: relative to the excitation
    /// x = X·sin(ωt).
    pub fundamental_phase_rad: f64,
}

impl Harmonic {
    /// An empty window for the frequency `freq_hz`.
    pub fn new(freq_hz: f64) -> Self {
        Self { omega: TAU * freq_hz, n: 0, sum: 0.0, sum_sq: 0.0, sum_sin: 0.0, sum_cos: 0.0 }
    }

    /// Adds the sample `value` taken at time `t_s`.
    #[inline]
    pub fn push(&mut self, t_s: f64, value: f64) {
        let (s, c) = (self.omega * t_s).sin_cos();
        self.n += 1;
        self.sum += value;
        self.sum_sq += value * value;
        self.sum_sin += value * s;
        self.sum_cos += value * c;
    }

    /// Mean, RMS about the mean and fundamental of the samples so far.
    pub fn summary(&self) -> HarmonicSummary {
        let n = self.n.max(1) as f64;
        let mean = self.sum / n;
        let var = (self.sum_sq / n - mean * mean).max(0.0);
        let a = 2.0 * self.sum_sin / n; // in-phase with sin(ωt), i.e. with x
        let b = 2.0 * self.sum_cos / n; // in quadrature, i.e. with ẋ
        HarmonicSummary {
            samples: self.n,
            mean,
            rms: var.sqrt(),
            fundamental_amplitude: a.hypot(b),
            fundamental_phase_rad: b.atan2(a),
        }
    }
}

/// Number of samples at `rate_hz` that span the largest whole number of periods of `freq_hz`
/// within `duration_s` (at least one period).
pub fn whole_period_samples(freq_hz: f64, rate_hz: f64, duration_s: f64) -> u64 {
    let periods = (duration_s * freq_hz).floor().max(1.0);
    (periods * rate_hz / freq_hz).round() as u64
}

/// Apparent stiffness from the RMS measure: √2·RMS(F - mean)/X, kN/mm.
pub fn apparent_stiffness_rms_kn_per_mm(force: &HarmonicSummary, amplitude_m: f64) -> f64 {
    std::f64::consts::SQRT_2 * force.rms / amplitude_m * 1e-6
}

/// Apparent stiffness from the fundamental: |F_1|/X, kN/mm.
pub fn apparent_stiffness_fundamental_kn_per_mm(force: &HarmonicSummary, amplitude_m: f64) -> f64 {
    force.fundamental_amplitude / amplitude_m * 1e-6
}

/// The paper's figures of the net force from its summary over whole periods, for the
/// excitation amplitude X (`amplitude_m`) and the flex plate's stiffness k.
pub fn net_force(force: &HarmonicSummary, amplitude_m: f64, spring_n_per_m: f64) -> bridge::summary::NetForce {
    let spring_amplitude_n = spring_n_per_m * amplitude_m;
    bridge::summary::NetForce {
        apparent_stiffness_rms_kn_per_mm: apparent_stiffness_rms_kn_per_mm(force, amplitude_m),
        apparent_stiffness_fundamental_kn_per_mm: apparent_stiffness_fundamental_kn_per_mm(force, amplitude_m),
        spring_stiffness_kn_per_mm: spring_n_per_m * 1e-6,
        net_force_rms_n: force.rms,
        net_force_fundamental_n: force.fundamental_amplitude,
        fundamental_phase_deg: force.fundamental_phase_rad.to_degrees(),
        rms_reduction: spring_amplitude_n / std::f64::consts::SQRT_2 / force.rms,
        fundamental_reduction: spring_amplitude_n / force.fundamental_amplitude,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pure_spring_gives_k_on_both_measures() {
        let (k, x_amp, f, rate) = (14.6e6, 0.18e-3, 7.5, 10_000.0);
        let n = whole_period_samples(f, rate, 1.0);
        let mut h = Harmonic::new(f);
        for i in 0..n {
            let t = 3.0 + i as f64 / rate; // any start time
            h.push(t, 123.0 + k * x_amp * (TAU * f * t).sin());
        }
        let s = h.summary();
        assert!((apparent_stiffness_rms_kn_per_mm(&s, x_amp) - 14.6).abs() < 1e-3);
        assert!((apparent_stiffness_fundamental_kn_per_mm(&s, x_amp) - 14.6).abs() < 1e-3);
        assert!(s.fundamental_phase_rad.abs() < 1e-3);
        assert!((s.mean - 123.0).abs() < 1e-3);
    }

    #[test]
    fn phase_follows_the_sine_convention() {
        let f = 20.0;
        let mut h = Harmonic::new(f);
        for i in 0..10_000 {
            let t = i as f64 / 10_000.0;
            h.push(t, 2.0 * (TAU * f * t + 0.7).sin() + 0.5 * (3.0 * TAU * f * t).sin());
        }
        let s = h.summary();
        assert!((s.fundamental_phase_rad - 0.7).abs() < 1e-9);
        assert!((s.fundamental_amplitude - 2.0).abs() < 1e-9);
        let rms = ((4.0 + 0.25) / 2.0_f64).sqrt();
        assert!((s.rms - rms).abs() < 1e-9);
    }
}
