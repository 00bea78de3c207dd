//! `hil experiment`: the paper's experiments (Section 5, Figures 20 and 21, Table 4) through the
//! bridge, plant and controller as separate processes: lock-step by default (reproducible), or
//! in real time.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use bridge_runtime::periods::PeriodRecord;
use controller::{AdaptiveConfig, Mode};
use indicatif::ProgressBar;
use nalgebra::Complex;
use serde::Serialize;

pub use bridge_runtime::results::{ActiveRecord, ActiveReport, Agreement, PassiveRecord, TrackReport};

use crate::session::{self, ControllerSpec, RunSummary};
use crate::spec::RunSpec;
use crate::terminal::progress;

/// What every experiment shares.
#[derive(Debug, Clone)]
pub struct ExperimentSpec {
    /// Excitation amplitude X, mm.
    pub amplitude_mm: f64,
    /// Preload T0 of the active experiments, N·m.
    pub mean_torque_nm: f64,
    /// Run at the tick rate instead of in lock-step.
    pub realtime: bool,
    /// Tick rate (the model's step in lock-step), Hz.
    pub rate_hz: f64,
    /// Settling time of the passive and searched points, s.
    pub settle_s: f64,
    /// Settling (convergence) time of the adaptive points, s.
    pub adaptive_settle_s: f64,
    /// Measuring time, s.
    pub measure_s: f64,
    /// Wait mode of the processes.
    pub wait: bridge::pacing::WaitMode,
    /// Run folder.
    pub dir: PathBuf,
    /// Plant parameter file.
    pub config: Option<PathBuf>,
    /// The controller under test where it is not ours: it replaces the adaptive controller (and
    /// the motor open circuit of the passive sweep); the search stays the paper's procedure.
    pub under_test: crate::spec::UnderTest,
    /// A fault file the plant injects in every run (`plant run --faults`).
    pub faults: Option<PathBuf>,
    /// Record each run (`recording.mcap` in its folder).
    pub record: bool,
}

/// One run of an experiment: `step` is a frequency step (to Hz, at s).
fn point(
    spec: &ExperimentSpec,
    tag: &str,
    freq_hz: f64,
    controller: ControllerSpec,
    (duration_s, settle_s): (f64, f64),
    step: Option<(f64, f64)>,
) -> Result<RunSummary> {
    let namespace = format!("exp-{}-{}", std::process::id(), tag.replace('.', "_"));
    let mut run = RunSpec::for_sweep(&namespace, spec.dir.join(tag), &controller)?;
    (run.rate_hz, run.duration_s, run.settle_s, run.wait) = (spec.rate_hz, duration_s, settle_s, spec.wait.into());
    (run.excitation.freq_hz, run.excitation.amplitude_mm, run.lockstep) = (freq_hz, spec.amplitude_mm, !spec.realtime);
    (run.config, run.faults.faults) = (spec.config.clone(), spec.faults.clone());
    (run.excitation.step_to_hz, run.excitation.step_at_s) = (step.map(|s| s.0), step.map(|s| s.1));
    run.record = spec.record.then(|| spec.dir.join(tag).join(crate::scenario::RECORDING));
    let s = session::run(&run.prepare()?.launch)?;
    if !s.accounting.accounted {
        bail!("run {} does not account for every sample", s.dir);
    }
    if s.plant.force.is_none() {
        bail!("run {} measured no force (too short?)", s.dir);
    }
    Ok(s)
}

/// The controller under test: the user's command or FMU if one was given, else ours in `mode`.
fn under_test(spec: &ExperimentSpec, mode: &Mode) -> Result<ControllerSpec> {
    spec.under_test.or(ControllerSpec::ours(mode))
}

fn force(s: &RunSummary) -> Result<&bridge::summary::ForceSummary> {
    s.plant.force.as_ref().with_context(|| format!("run {} measured no force", s.dir))
}

fn params(spec: &ExperimentSpec) -> Result<plant::Params> {
    Ok(match &spec.config {
        Some(p) => plant::Params::load(p)?,
        None => plant::Params::table3(),
    })
}

/// The passive sweep: the motor open circuit (zero torque).
pub fn passive(spec: &ExperimentSpec, freqs: &[f64]) -> Result<Vec<PassiveRecord>> {
    let bar = progress(freqs.len() as u64, "passive");
    let mut out = Vec::new();
    for &f in freqs {
        bar.set_message(format!("{f} Hz"));
        let s = point(
            spec,
            &format!("passive-{f}"),
            f,
            under_test(spec, &Mode::Passive { torque_nm: 0.0 })?,
            (spec.settle_s + spec.measure_s, spec.settle_s),
            None,
        )?;
        let fs = force(&s)?;
        out.push(PassiveRecord {
            freq_hz: f,
            method: spec.under_test.method("open-circuit").into(),
            controller_cmd: spec.under_test.controller_cmd.clone(),
            controller_fmu: spec.under_test.controller_fmu.clone(),
            apparent_stiffness_rms_kn_per_mm: fs.net.apparent_stiffness_rms_kn_per_mm,
            apparent_stiffness_fundamental_kn_per_mm: fs.net.apparent_stiffness_fundamental_kn_per_mm,
            net_force_rms_n: fs.net.net_force_rms_n,
            deadline_misses: s.plant.deadline_misses,
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(out)
}

fn active_record(
    spec: &ExperimentSpec,
    f: f64,
    method: &str,
    s: &RunSummary,
    torque: Complex<f64>,
    runs: u32,
) -> Result<ActiveRecord> {
    let p = params(spec)?;
    let loss_free = plant::linear::LinearParams::from_params(&p, "").loss_free_torque_nm(spec.amplitude_mm * 1e-3);
    let fs = force(s)?;
    Ok(ActiveRecord {
        freq_hz: f,
        method: method.into(),
        controller_cmd: spec.under_test.controller_cmd.clone().filter(|_| method == "controller-cmd"),
        controller_fmu: spec.under_test.controller_fmu.clone().filter(|_| method == "controller-fmu"),
        torque_amplitude_nm: torque.norm(),
        torque_phase_deg: torque.arg().to_degrees(),
        apparent_stiffness_rms_kn_per_mm: fs.net.apparent_stiffness_rms_kn_per_mm,
        apparent_stiffness_fundamental_kn_per_mm: fs.net.apparent_stiffness_fundamental_kn_per_mm,
        rms_reduction: fs.net.rms_reduction,
        fundamental_reduction: fs.net.fundamental_reduction,
        fundamental_reduction_db: 20.0 * fs.net.fundamental_reduction.log10(),
        loss_free_torque_nm: loss_free,
        torque_over_loss_free: torque.norm() / loss_free,
        runs,
    })
}

/// The active experiment by the paper's procedure: the amplitude and phase of the sinusoidal
/// demand that null the force's fundamental, each trial a run through the bridge.
pub fn active_search(spec: &ExperimentSpec, f: f64, bar: &ProgressBar) -> Result<ActiveRecord> {
    let p = params(spec)?;
    let spring = p.flex_plate.stiffness_n_per_m * spec.amplitude_mm * 1e-3;
    let capacity = p.drive.rating().dynamic_capacity_nm(spec.mean_torque_nm);
    let mut n = 0;
    let mut runs = Vec::new();
    let (tau, _, _) =
        plant::sim::secant_null(1e-4 * spring, 16, capacity, |tau: Complex<f64>| -> Result<Complex<f64>> {
            n += 1;
            bar.set_message(format!("{f} Hz search, run {n}"));
            let mode = Mode::Sine {
                mean_nm: spec.mean_torque_nm,
                amplitude_nm: tau.norm(),
                freq_hz: f,
                phase_deg: tau.arg().to_degrees(),
            };
            let s = point(
                spec,
                &format!("search-{f}-{n}"),
                f,
                // Our sine, whoever is under test: the search is the paper's procedure.
                ControllerSpec::ours(&mode),
                (spec.settle_s + spec.measure_s, spec.settle_s),
                None,
            )?;
            let fs = force(&s)?;
            let phasor = Complex::from_polar(fs.net.net_force_fundamental_n, fs.net.fundamental_phase_deg.to_radians());
            runs.push((tau, s));
            Ok(phasor)
        })?;
    let Some((_, s)) = runs.into_iter().find(|(t, _)| *t == tau) else {
        bail!("the search ended on an untried torque")
    };
    active_record(spec, f, "search", &s, tau, n)
}

/// The active experiment by the controller under test (our adaptive controller, or the user's
/// command): its torque, as the plant's drive applied it.
pub fn active_adaptive(spec: &ExperimentSpec, f: f64, bar: &ProgressBar) -> Result<ActiveRecord> {
    bar.set_message(format!("{f} Hz adaptive"));
    let mode = Mode::Adaptive(AdaptiveConfig { mean_nm: spec.mean_torque_nm, ..AdaptiveConfig::default() });
    let s = point(
        spec,
        &format!("{}-{f}", spec.under_test.method("adaptive")),
        f,
        under_test(spec, &mode)?,
        (spec.adaptive_settle_s + spec.measure_s, spec.adaptive_settle_s),
        None,
    )?;
    let fs = force(&s)?;
    let torque = Complex::from_polar(fs.torque_amplitude_nm, fs.torque_phase_deg.to_radians());
    active_record(spec, f, spec.under_test.method("adaptive"), &s, torque, 1)
}

/// Search and adaptive compared at each frequency both were run at.
pub fn agreement(records: &[ActiveRecord]) -> Vec<Agreement> {
    let mut out = Vec::new();
    for s in records.iter().filter(|r| r.method == "search") {
        if let Some(a) = records.iter().find(|r| r.method != "search" && r.freq_hz == s.freq_hz) {
            let mut dphi = a.torque_phase_deg - s.torque_phase_deg;
            dphi -= 360.0 * (dphi / 360.0).round();
            out.push(Agreement {
                freq_hz: s.freq_hz,
                method: a.method.clone(),
                amplitude_difference_percent: 100.0 * (a.torque_amplitude_nm - s.torque_amplitude_nm)
                    / s.torque_amplitude_nm,
                phase_difference_deg: dphi,
            });
        }
    }
    out
}

/// A step of the excitation frequency mid-run with the controller under test (our adaptive
/// controller, or the user's command).
pub fn track(
    spec: &ExperimentSpec,
    from_hz: f64,
    to_hz: f64,
    step_at_s: f64,
    after_s: f64,
    threshold_db: f64,
) -> Result<TrackReport> {
    let bar = progress(1, "track");
    bar.set_message(format!("{from_hz} -> {to_hz} Hz"));
    let mode = Mode::Adaptive(AdaptiveConfig { mean_nm: spec.mean_torque_nm, ..AdaptiveConfig::default() });
    let s = point(
        spec,
        &format!("track-{from_hz}-{to_hz}"),
        from_hz,
        under_test(spec, &mode)?,
        (step_at_s + after_s, step_at_s),
        Some((to_hz, step_at_s)),
    )?;
    bar.finish_and_clear();
    let spring = params(spec)?.flex_plate.stiffness_n_per_m * spec.amplitude_mm * 1e-3;
    let periods = PeriodRecord::read_csv(&Path::new(&s.dir).join(PeriodRecord::FILE))?;
    let db = |p: &PeriodRecord| 20.0 * (spring / p.force_fundamental_n).log10();
    let mean_db = |from: f64, to: f64| {
        let v: Vec<f64> =
            periods.iter().filter(|p| p.end_s > from && p.end_s <= to).map(|p| p.force_fundamental_n).collect();
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        20.0 * (spring / mean).log10()
    };
    let after: Vec<&PeriodRecord> = periods.iter().filter(|p| p.end_s > step_at_s).collect();
    let worst_after_db = after.iter().map(|p| db(p)).fold(f64::INFINITY, f64::min);
    // The last period below the threshold; reconverged from the end of the next one on.
    let reconvergence_s = match after.iter().rposition(|p| db(p) < threshold_db) {
        None => Some(0.0),
        Some(i) if i + 1 < after.len() => Some(after[i].end_s - step_at_s),
        Some(_) => None,
    };
    let end = step_at_s + after_s;
    Ok(TrackReport {
        method: spec.under_test.method("adaptive").into(),
        controller_cmd: spec.under_test.controller_cmd.clone(),
        controller_fmu: spec.under_test.controller_fmu.clone(),
        from_hz,
        to_hz,
        step_at_s,
        reduction_before_db: mean_db(step_at_s - 1.0, step_at_s),
        worst_after_db,
        reconvergence_s,
        threshold_db,
        reduction_after_db: mean_db(end - 1.0, end),
        rms_reduction_after: force(&s)?.net.rms_reduction,
        dir: s.dir.clone(),
    })
}

/// Writes records as CSV with a header of their field names.
pub fn write_csv<T: Serialize>(path: &Path, records: &[T]) -> Result<()> {
    let mut text = String::new();
    for (i, r) in records.iter().enumerate() {
        let v = serde_json::to_value(r)?;
        let Some(map) = v.as_object() else { bail!("a record is not a table") };
        if i == 0 {
            text += &map.keys().cloned().collect::<Vec<_>>().join(",");
            text += "\n";
        }
        let row: Vec<String> = map.values().map(|x| x.as_str().map_or_else(|| x.to_string(), str::to_string)).collect();
        text += &row.join(",");
        text += "\n";
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}
