//! `hil margin`: one fault dimension swept against the controller under test, each value a run
//! through the bridge (lock-step by default), with the value beyond which it no longer converges;
//! and, for an added delay, the margin the adaptive controller's update law predicts.
//!
//! # The theory (tests/README.md, "Injected faults and timing margins")
//! Once every two periods the adaptive controller moves its torque phasor by `τ ← τ − μ·E/Ĝ`.
//! Near its optimum the force phasor is affine in the applied torque, `E = E* + G·(τ − τ*)`, so
//! one update maps the error to `E' = (1 − μ·G/Ĝ)·E`. With `G/Ĝ = ρ·e^{jφ}` it contracts iff
//! `|1 − μ·ρ·e^{jφ}| < 1`, i.e. iff `cos φ > μ·ρ/2`. A command delay τ_d multiplies G by
//! `e^{−j·2π·f·τ_d}` (360·f·τ_d degrees of lag), so with Ĝ held (identification 0) the loop
//! converges for `τ_d < (φ0 + acos(μ·ρ/2)) / (2π·f)`, φ0 and ρ those of the rig without delay.
//! At μ = 0.7 and ρ = 1 that is 69.5° of phase: 9.65 ms at 20 Hz, 19.3 ms at 10 Hz.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use bridge::pacing::WaitMode;
use bridge_runtime::periods::PeriodRecord;
use controller::AdaptiveConfig;
use nalgebra::Complex;
use plant::faults::{CommandFaults, Distribution, FaultFile, SensorFaults};
use plant::sim::{self, SimSpec};

pub use bridge_runtime::results::{DelayTheory, MarginPoint, MarginReport};

use crate::session::{self, ControllerSpec, RunSummary};
use crate::spec::RunSpec;
use crate::terminal::progress;

/// The fault dimension swept.
#[derive(Debug, Clone, PartialEq)]
pub enum Dimension {
    /// An added command delay, ms.
    DelayMs,
    /// Command jitter, ms (on top of the base scenario's delay), of this shape.
    JitterMs(Distribution),
    /// The probability that a command is dropped.
    Drop,
    /// Gaussian noise on a sensor channel, its standard deviation in the channel's unit.
    Noise(String),
}

impl Dimension {
    /// Its name in the report (`delay_ms`, `jitter_ms`, `drop`, `noise`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::DelayMs => "delay_ms",
            Self::JitterMs(_) => "jitter_ms",
            Self::Drop => "drop",
            Self::Noise(_) => "noise",
        }
    }

    /// The base scenario with this dimension set to `value`.
    pub fn apply(&self, base: &FaultFile, value: f64) -> FaultFile {
        let mut s = base.clone();
        let command = || base.command.clone().unwrap_or_default();
        match self {
            Self::DelayMs => s.command = Some(CommandFaults { delay_ms: value, delay_ticks: None, ..command() }),
            Self::JitterMs(shape) => {
                let c = CommandFaults { jitter_ms: value, jitter_distribution: *shape, jitter_hgrm: None, ..command() };
                s.command = Some(CommandFaults { jitter_table: Vec::new(), ..c });
            }
            Self::Drop => s.command = Some(CommandFaults { drop: value, ..command() }),
            Self::Noise(channel) => {
                let sensor = base.sensors.get(channel).cloned().unwrap_or_default();
                s.sensors.insert(channel.clone(), SensorFaults { noise: value, ..sensor });
            }
        }
        s
    }
}

/// What a sweep runs.
#[derive(Debug, Clone)]
pub struct MarginSpec {
    /// The dimension swept and its values, in order.
    pub dimension: Dimension,
    /// The values.
    pub values: Vec<f64>,
    /// The faults held fixed beside the swept one.
    pub base: FaultFile,
    /// Excitation frequency, Hz.
    pub freq_hz: f64,
    /// Excitation amplitude, mm.
    pub amplitude_mm: f64,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// On the clock instead of in lock-step.
    pub realtime: bool,
    /// Wait mode (real time).
    pub wait: WaitMode,
    /// Length of each run, periods of the excitation.
    pub periods: u32,
    /// The last this many periods are the run's figures.
    pub measure_periods: u32,
    /// Converged: the force's fundamental over the measured periods below this fraction of
    /// the spring alone's (k·X).
    pub threshold: f64,
    /// The controller under test.
    pub controller: ControllerSpec,
    /// Plant parameter file.
    pub config: Option<PathBuf>,
    /// Run folder.
    pub dir: PathBuf,
}

/// The predicted delay margin of the adaptive controller `cfg` at `freq_hz`, X `amplitude_m`,
/// ticking at `rate_hz`; `None` if it does not converge even without a delay.
pub fn delay_theory(
    params: &plant::Params,
    cfg: &AdaptiveConfig,
    freq_hz: f64,
    amplitude_m: f64,
    rate_hz: f64,
) -> Option<DelayTheory> {
    let base = SimSpec { amplitude_m, mean_torque_nm: cfg.mean_nm, rate_hz, ..SimSpec::paper(freq_hz) };
    let optimum = sim::search_cancelling_torque(params, &base, 1e-4);
    let tau = Complex::from_polar(optimum.torque_amplitude_nm, optimum.torque_phase_deg.to_radians());
    let force = |t: Complex<f64>| {
        let spec = SimSpec { torque_amplitude_nm: t.norm(), torque_phase_deg: t.arg().to_degrees(), ..base.clone() };
        sim::fundamental_phasor(&sim::simulate(params, &spec, |_, _| {}))
    };
    // Central differences along both axes, averaged (the friction makes the map only nearly
    // complex-linear).
    let d = 0.1;
    let along_re = (force(tau + d) - force(tau - d)) / (2.0 * d);
    let along_im = (force(tau + Complex::i() * d) - force(tau - Complex::i() * d)) / (Complex::i() * 2.0 * d);
    let measured = (along_re + along_im) * 0.5;
    let model = cfg.initial_path();
    let ratio = measured / model;
    let half = cfg.gain * ratio.norm() / 2.0;
    if half >= 1.0 {
        return None;
    }
    let limit_deg = half.acos().to_degrees();
    let phase_error_deg = ratio.arg().to_degrees();
    Some(DelayTheory {
        path_model_amplitude: model.norm(),
        path_model_phase_deg: model.arg().to_degrees(),
        path_measured_amplitude: measured.norm(),
        path_measured_phase_deg: measured.arg().to_degrees(),
        ratio: ratio.norm(),
        phase_error_deg,
        gain: cfg.gain,
        limit_deg,
        margin_ms: (phase_error_deg + limit_deg) / (360.0 * freq_hz) * 1e3,
    })
}

/// Runs the sweep: one run per value, in order.
pub fn sweep(spec: &MarginSpec, params: &plant::Params) -> Result<Vec<MarginPoint>> {
    let spring_n = params.flex_plate.stiffness_n_per_m * spec.amplitude_mm * 1e-3;
    let bar = progress(spec.values.len() as u64, "margin");
    let mut points = Vec::new();
    for (i, &value) in spec.values.iter().enumerate() {
        bar.set_message(format!("{} = {value}", spec.dimension.name()));
        let s = run_one(spec, i, value)?;
        points.push(point(&s, value, spring_n * spec.threshold, spec.measure_periods as usize)?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(points)
}

/// The margin of a sweep: the largest value before the first that does not converge, and
/// whether every value converged.
pub fn margin(points: &[MarginPoint]) -> (Option<f64>, bool) {
    match points.iter().position(|p| !p.converged) {
        Some(0) => (None, false),
        Some(i) => (Some(points[i - 1].value), false),
        None => (points.last().map(|p| p.value), true),
    }
}

/// Length of each run, s.
pub fn run_s(spec: &MarginSpec) -> f64 {
    f64::from(spec.periods) / spec.freq_hz
}

fn run_one(spec: &MarginSpec, i: usize, value: f64) -> Result<RunSummary> {
    let dir = spec.dir.join(format!("{:02}-{}-{value}", i, spec.dimension.name()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let scenario = dir.join("faults.toml");
    std::fs::write(&scenario, spec.dimension.apply(&spec.base, value).to_toml())
        .with_context(|| format!("writing {}", scenario.display()))?;
    let run_s = run_s(spec);
    let settle_s = run_s - f64::from(spec.measure_periods) / spec.freq_hz;
    let mut run = RunSpec::for_sweep(&format!("margin-{}-{i}", std::process::id()), dir, &spec.controller)?;
    (run.rate_hz, run.duration_s, run.settle_s, run.wait) = (spec.rate_hz, run_s, settle_s, spec.wait.into());
    (run.excitation.freq_hz, run.excitation.amplitude_mm, run.lockstep) =
        (spec.freq_hz, spec.amplitude_mm, !spec.realtime);
    (run.config, run.faults.faults) = (spec.config.clone(), Some(scenario));
    let s = session::run(&run.prepare()?.launch)?;
    if !s.accounting.accounted {
        bail!("run {} does not account for every sample", s.dir);
    }
    Ok(s)
}

/// A run's figures against the threshold `threshold_n` (N of force fundamental), its
/// convergence time over windows of `window` periods.
fn point(s: &RunSummary, value: f64, threshold_n: f64, window: usize) -> Result<MarginPoint> {
    let Some(f) = &s.plant.force else { bail!("run {} measured no force (too short?)", s.dir) };
    let periods = PeriodRecord::read_csv(&Path::new(&s.dir).join(PeriodRecord::FILE))?;
    let converged = f.net.net_force_fundamental_n < threshold_n;
    let converge_s = converged.then(|| converge_s(&periods, threshold_n, window));
    Ok(MarginPoint {
        value,
        rms_reduction: f.net.rms_reduction,
        fundamental_reduction: f.net.fundamental_reduction,
        converged,
        converge_s,
        peak_torque_nm: s.plant.peak_torque_nm,
        dir: s.dir.clone(),
    })
}

/// The end of the first period of the last window of `window` periods whose mean fundamental
/// is at or above `threshold_n`: from there on every window is below it (0 if none was above).
/// A window, not a period: one period's fundamental is noisy where commands jitter or drop.
fn converge_s(periods: &[PeriodRecord], threshold_n: f64, window: usize) -> f64 {
    let window = window.clamp(1, periods.len().max(1));
    let means = periods.windows(window).map(|w| w.iter().map(|p| p.force_fundamental_n).sum::<f64>() / w.len() as f64);
    match means.collect::<Vec<_>>().iter().rposition(|&m| m >= threshold_n) {
        Some(j) => periods[j].end_s,
        None => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convergence_is_the_end_of_the_last_window_above_the_threshold() {
        let p = |end_s: f64, f: f64| PeriodRecord { end_s, force_fundamental_n: f, ..PeriodRecord::default() };
        // A decay with one noisy period after it: windows of 3 ride over the spike.
        let periods = [p(0.1, 9.0), p(0.2, 5.0), p(0.3, 1.0), p(0.4, 0.5), p(0.5, 2.5), p(0.6, 0.2), p(0.7, 0.1)];
        assert_eq!(converge_s(&periods, 2.0, 3), 0.2);
        assert_eq!(converge_s(&periods, 2.0, 1), 0.5);
        assert_eq!(converge_s(&periods, 10.0, 3), 0.0);
    }

    fn at(value: f64, converged: bool) -> MarginPoint {
        MarginPoint {
            value,
            rms_reduction: 1.0,
            fundamental_reduction: 1.0,
            converged,
            converge_s: None,
            peak_torque_nm: 0.0,
            dir: String::new(),
        }
    }

    #[test]
    fn the_margin_is_the_last_value_before_the_first_failure() {
        assert_eq!(margin(&[at(0.0, true), at(1.0, true), at(2.0, false), at(3.0, true)]), (Some(1.0), false));
        assert_eq!(margin(&[at(0.0, false), at(1.0, true)]), (None, false));
        assert_eq!(margin(&[at(0.0, true), at(1.0, true)]), (Some(1.0), true));
    }

    #[test]
    fn a_dimension_changes_only_its_own_key() {
        let base = FaultFile::from_toml("seed = 4\n[command]\ndelay_ms = 3\ndrop = 0.1\n", "base").unwrap();
        let s = Dimension::Drop.apply(&base, 0.2);
        let c = s.command.as_ref().unwrap();
        assert_eq!((c.delay_ms, c.drop, s.seed), (3.0, 0.2, 4));
        let s = Dimension::Noise("p1_pa".into()).apply(&base, 5e3);
        assert_eq!(s.sensors["p1_pa"].noise, 5e3);
        assert_eq!(s.command, base.command);
    }
}
