//! In-process simulation of one operating point (`plant simulate`) and the paper's search for the
//! sinusoidal torque that minimises the net force (Section 5).

use std::f64::consts::TAU;

use nalgebra::Complex;
use serde::Serialize;

use crate::excitation::Excitation;
use crate::measure::{self, Harmonic};
use crate::model::{Output, Plant};
use crate::params::Params;
use bridge::sensor_flags;
use bridge::summary::NetForce;

/// One operating point: x = X·sin(2π·f·t), T = T0 + Ta·sin(2π·f·t + φ).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimSpec {
    /// Excitation frequency f, Hz.
    pub freq_hz: f64,
    /// Displacement amplitude X, m.
    pub amplitude_m: f64,
    /// Mean (preload) torque T0, N·m.
    pub mean_torque_nm: f64,
    /// Dynamic torque amplitude Ta, N·m.
    pub torque_amplitude_nm: f64,
    /// Torque phase φ relative to the displacement, degrees.
    pub torque_phase_deg: f64,
    /// Time left to settle before measuring, s.
    pub settle_s: f64,
    /// Measuring time, s (rounded down to whole periods, at least one).
    pub measure_s: f64,
    /// Plant tick rate, Hz (the torque is held over each tick).
    pub rate_hz: f64,
}

impl SimSpec {
    /// The paper's conditions: 0.18 mm, motor open circuit, 10 kHz ticks.
    pub fn paper(freq_hz: f64) -> Self {
        Self {
            freq_hz,
            amplitude_m: 0.18e-3,
            mean_torque_nm: 0.0,
            torque_amplitude_nm: 0.0,
            torque_phase_deg: 0.0,
            settle_s: 1.5,
            measure_s: 1.0,
            rate_hz: 10_000.0,
        }
    }

    /// The torque demand at time `t`, N·m.
    pub fn torque_demand_nm(&self, t: f64) -> f64 {
        self.mean_torque_nm
            + self.torque_amplitude_nm * (TAU * self.freq_hz * t + self.torque_phase_deg.to_radians()).sin()
    }
}

/// The figures of one operating point, over whole periods after settling.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimReport {
    /// Excitation frequency, Hz.
    pub freq_hz: f64,
    /// Displacement amplitude, mm.
    pub amplitude_mm: f64,
    /// The net force's figures.
    #[serde(flatten)]
    pub net: NetForce,
    /// Mean of F_Ne, N.
    pub net_force_mean_n: f64,
    /// Least P1 while measuring, bar.
    pub p1_bar_min: f64,
    /// Greatest P1 while measuring, bar.
    pub p1_bar_max: f64,
    /// Least P2 while measuring, bar.
    pub p2_bar_min: f64,
    /// Greatest P2 while measuring, bar.
    pub p2_bar_max: f64,
    /// Largest |applied torque| while measuring, N·m.
    pub torque_peak_nm: f64,
    /// Whether the drive limited the torque at any time.
    pub saturated: bool,
    /// Whether a relief valve opened at any time.
    pub relief_opened: bool,
    /// Whether a line pressure sat on its floor at any time.
    pub pressure_floor_hit: bool,
    /// Ticks measured.
    pub samples: u64,
    /// Ticks measured outside the model's envelope: a line pressure beyond the sensors' range, a
    /// force beyond the load cell's or a non-finite state (the figures then are not the rig's).
    pub envelope_ticks: u64,
    /// Ticks outside the envelope while settling (the start's transient), not measured.
    pub envelope_ticks_settling: u64,
    /// Internal integration step, s.
    pub substep_s: f64,
}

/// Runs one operating point; `observe` sees the demand and the output of every tick.
pub fn simulate(params: &Params, spec: &SimSpec, mut observe: impl FnMut(f64, &Output)) -> SimReport {
    let excitation = Excitation::Sine { amplitude_m: spec.amplitude_m, freq_hz: spec.freq_hz };
    let mut plant = Plant::new(params, excitation);
    let dt = 1.0 / spec.rate_hz;
    let settle_ticks = (spec.settle_s * spec.rate_hz).round() as u64;
    let measure_ticks = measure::whole_period_samples(spec.freq_hz, spec.rate_hz, spec.measure_s);
    let mut force = Harmonic::new(spec.freq_hz);
    let (mut p1, mut p2) = ((f64::INFINITY, f64::NEG_INFINITY), (f64::INFINITY, f64::NEG_INFINITY));
    let mut torque_peak: f64 = 0.0;
    let mut all_flags = 0u32;
    let (mut envelope_ticks, mut envelope_ticks_settling) = (0, 0);
    for tick in 0..settle_ticks + measure_ticks {
        let demand = spec.torque_demand_nm(plant.time_s());
        let out = plant.step(demand, dt);
        all_flags |= out.flags;
        let outside = u64::from(out.flags & sensor_flags::OUT_OF_ENVELOPE != 0);
        if tick >= settle_ticks {
            envelope_ticks += outside;
        } else {
            envelope_ticks_settling += outside;
        }
        observe(demand, &out);
        if tick >= settle_ticks {
            let ch = &out.channels;
            force.push(out.sim_time_s, ch.load_cell_force_n);
            p1 = (p1.0.min(ch.p1_pa), p1.1.max(ch.p1_pa));
            p2 = (p2.0.min(ch.p2_pa), p2.1.max(ch.p2_pa));
            torque_peak = torque_peak.max(out.applied_torque_nm.abs());
        }
    }
    let s = force.summary();
    SimReport {
        freq_hz: spec.freq_hz,
        amplitude_mm: spec.amplitude_m * 1e3,
        net: measure::net_force(&s, spec.amplitude_m, params.flex_plate.stiffness_n_per_m),
        net_force_mean_n: s.mean,
        p1_bar_min: p1.0 * 1e-5,
        p1_bar_max: p1.1 * 1e-5,
        p2_bar_min: p2.0 * 1e-5,
        p2_bar_max: p2.1 * 1e-5,
        torque_peak_nm: torque_peak,
        saturated: all_flags & (sensor_flags::PEAK_LIMIT | sensor_flags::CONTINUOUS_LIMIT) != 0,
        relief_opened: all_flags & sensor_flags::RELIEF_OPEN != 0,
        pressure_floor_hit: all_flags & sensor_flags::PRESSURE_FLOOR != 0,
        samples: s.samples,
        envelope_ticks,
        envelope_ticks_settling,
        substep_s: plant.max_substep_s(),
    }
}

/// The result of [`search_cancelling_torque`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchResult {
    /// The torque amplitude found, N·m.
    pub torque_amplitude_nm: f64,
    /// Its phase relative to x, degrees, in (-180, 180].
    pub torque_phase_deg: f64,
    /// Simulations run.
    pub evaluations: u32,
    /// The operating point at the torque found.
    pub report: SimReport,
}

/// The complex secant (Broyden) iteration behind the paper's procedure: finds the torque phasor
/// τ = Ta·e^{jφ} whose force fundamental `eval(τ)` (a phasor, N) is below `tolerance`, starting
/// from τ = 0 and a probe of 0.5 N·m, within `max_evals` evaluations and `|τ| <= max_norm` (the
/// drive's capacity). Each step is the secant's Newton step, at most 1 N·m long; a step that does
/// not lower |eval| is not taken but still improves the slope (so the search survives the
/// strongly nonlinear points, e.g. cavitation near the hydraulic resonance). `eval` may fail (a
/// run through the bridge, say). Returns the best τ, its |eval| and the evaluations used.
pub fn secant_null<E>(
    tolerance: f64,
    max_evals: u32,
    max_norm: f64,
    mut eval: impl FnMut(Complex<f64>) -> Result<Complex<f64>, E>,
) -> Result<(Complex<f64>, f64, u32), E> {
    let project = |t: Complex<f64>| if t.norm() > max_norm { t * (max_norm / t.norm()) } else { t };
    let mut best = Complex::new(0.0, 0.0);
    let mut f_best = eval(best)?;
    let probe = project(Complex::new(0.5, 0.0));
    let f_probe = eval(probe)?;
    let mut slope = (f_probe - f_best) / probe;
    if f_probe.norm() < f_best.norm() {
        (best, f_best) = (probe, f_probe);
    }
    let mut evaluations = 2;
    while f_best.norm() > tolerance && evaluations < max_evals && slope.norm().is_normal() {
        let mut step = -f_best / slope;
        if step.norm() > 1.0 {
            step /= step.norm();
        }
        let candidate = project(best + step);
        if (candidate - best).norm() < 1e-9 {
            break; // on the drive's limit and pushing outwards: the best there is
        }
        let f = eval(candidate)?;
        evaluations += 1;
        slope = (f - f_best) / (candidate - best);
        if f.norm() < f_best.norm() {
            (best, f_best) = (candidate, f);
        }
    }
    Ok((best, f_best.norm(), evaluations))
}

/// The phasor of a report's force fundamental, N.
pub fn fundamental_phasor(r: &SimReport) -> Complex<f64> {
    Complex::from_polar(r.net.net_force_fundamental_n, r.net.fundamental_phase_deg.to_radians())
}

/// The paper's procedure, automated: the amplitude and phase of the sinusoidal torque demand at
/// the excitation frequency that null the fundamental of the net force. The fundamental is close
/// to affine in the complex torque τ = Ta·e^{jφ}, so a complex secant iteration finds the null
/// in a few simulations; it stops when the fundamental is below `tolerance` of k·X.
pub fn search_cancelling_torque(params: &Params, base: &SimSpec, tolerance: f64) -> SearchResult {
    let spring = params.flex_plate.stiffness_n_per_m * base.amplitude_m;
    let run = |tau: Complex<f64>| {
        let spec =
            SimSpec { torque_amplitude_nm: tau.norm(), torque_phase_deg: tau.arg().to_degrees(), ..base.clone() };
        simulate(params, &spec, |_, _| {})
    };
    let max_norm = params.drive.rating().dynamic_capacity_nm(base.mean_torque_nm);
    let result: Result<_, std::convert::Infallible> =
        secant_null(tolerance * spring, 20, max_norm, |tau| Ok(fundamental_phasor(&run(tau))));
    let (tau, _, evaluations) = match result {
        Ok(v) => v,
        Err(never) => match never {},
    };
    SearchResult {
        torque_amplitude_nm: tau.norm(),
        torque_phase_deg: tau.arg().to_degrees(),
        evaluations,
        report: run(tau),
    }
}
