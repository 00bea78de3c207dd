//! `hil experiment`: the paper's experiments, their tables printed and their results written.

use std::path::PathBuf;

use anyhow::{Result, bail};
use bridge_runtime::cli::{Values, bad_input, duration_s, excitation_values, finite, positive, tick_rate_hz};
use clap::{Subcommand, ValueEnum};

use crate::experiment::{self, ActiveRecord, ActiveReport, ExperimentSpec, PassiveRecord, TrackReport};
use crate::launch;

/// `hil experiment`.
#[derive(clap::Args)]
pub struct ExperimentArgs {
    /// Which experiment.
    #[command(subcommand)]
    pub which: Which,
    /// Excitation amplitude X, mm.
    #[arg(long, global = true, default_value_t = 0.18, value_parser = positive)]
    pub amplitude_mm: f64,
    /// Preload of the active experiments, N·m.
    #[arg(long, global = true, default_value_t = 1.0, allow_negative_numbers = true, value_parser = finite)]
    pub mean_torque_nm: f64,
    /// Run at the tick rate instead of in lock-step.
    #[arg(long, global = true)]
    pub realtime: bool,
    /// Tick rate (the model's step in lock-step), Hz.
    #[arg(long, global = true, default_value_t = 10_000.0, value_parser = tick_rate_hz)]
    pub rate_hz: f64,
    /// Settling time of the passive and searched points, s.
    #[arg(long, global = true, default_value_t = 1.5, value_parser = duration_s)]
    pub settle_s: f64,
    /// Convergence time given to the adaptive controller, s.
    #[arg(long, global = true, default_value_t = 3.0, value_parser = duration_s)]
    pub adaptive_settle_s: f64,
    /// Measuring time, s.
    #[arg(long, global = true, default_value_t = 1.0, value_parser = positive)]
    pub measure_s: f64,
    /// A TOML parameter file for the plant.
    #[arg(long, global = true)]
    pub config: Option<PathBuf>,
    /// Also write the records as CSV here.
    #[arg(long, global = true)]
    pub csv: Option<PathBuf>,
    /// Inject the faults of this fault file into the plant in every run (TOML;
    /// tests/README.md, "Injected faults"); the search's in-process model has none.
    #[arg(long, global = true)]
    pub faults: Option<PathBuf>,
    /// Record each run at full rate: `recording.mcap` in its folder (as `hil run --record`).
    #[arg(long, global = true)]
    pub record: bool,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub sweep: super::SweepFlags,
}

/// The experiments.
#[derive(Subcommand)]
pub enum Which {
    /// Apparent stiffness per frequency with the motor open circuit (Figure 20), or with the
    /// controller under test (--controller-cmd) in its place.
    Passive {
        /// Excitation frequencies, Hz: a list (`5,20`), a range START:STOP:STEP, or both.
        #[arg(long, default_value = "5:30:2.5", value_parser = excitation_values)]
        freqs: Values,
    },
    /// The torque that minimises the net force per frequency (Figure 21, Table 4).
    Active {
        /// Excitation frequencies, Hz: a list (`5,20`), a range START:STOP:STEP, or both.
        #[arg(long, default_value = "5:30:2.5", value_parser = excitation_values)]
        freqs: Values,
        /// search (the paper's procedure), adaptive (the controller), or both.
        #[arg(long, value_enum, default_value_t = Method::Both)]
        method: Method,
    },
    /// A step of the excitation frequency mid-run, with the controller under test (ours: the
    /// adaptive controller).
    Track {
        /// Frequency before the step, Hz.
        #[arg(long, default_value_t = 20.0, value_parser = positive)]
        from_hz: f64,
        /// Frequency after the step, Hz.
        #[arg(long, default_value_t = 18.0, value_parser = positive)]
        to_hz: f64,
        /// When the step comes, s (the controller starts cold at 0).
        #[arg(long, default_value_t = 4.0, value_parser = positive)]
        step_at_s: f64,
        /// How long to run after the step, s (more than 1).
        #[arg(long, default_value_t = 4.0, value_parser = positive)]
        after_s: f64,
        /// The fundamental's reduction that counts as converged, dB.
        #[arg(long, default_value_t = 20.0, value_parser = finite)]
        threshold_db: f64,
    },
}

impl Which {
    /// The experiment's name (its JSON file and run folder).
    pub fn name(&self) -> &'static str {
        match self {
            Which::Passive { .. } => "passive",
            Which::Active { .. } => "active",
            Which::Track { .. } => "track",
        }
    }
}

/// How the active experiment finds its torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// The paper's procedure: a sinusoidal demand searched run by run.
    Search,
    /// The adaptive controller.
    Adaptive,
    /// Both, and how well they agree.
    Both,
}

/// Runs the experiment asked for; one refused or failed before it wrote anything leaves no empty
/// folder behind.
pub fn main(a: &ExperimentArgs) -> Result<()> {
    let name = a.which.name();
    if let Some(f) = &a.faults {
        plant::faults::FaultFile::load(f).map_err(bad_input)?;
    }
    launch::in_run_dir(a.sweep.out.as_deref(), &format!("{name}-"), |dir| run(a, name, &dir))
}

/// The experiment, its results into `dir`.
fn run(a: &ExperimentArgs, name: &str, dir: &std::path::Path) -> Result<()> {
    let spec = ExperimentSpec {
        amplitude_mm: a.amplitude_mm,
        mean_torque_nm: a.mean_torque_nm,
        realtime: a.realtime,
        rate_hz: a.rate_hz,
        settle_s: a.settle_s,
        adaptive_settle_s: a.adaptive_settle_s,
        measure_s: a.measure_s,
        wait: a.sweep.wait,
        dir: dir.to_path_buf(),
        config: a.config.clone(),
        under_test: a.sweep.under_test.clone(),
        faults: a.faults.clone(),
        record: a.record,
    };
    let how = if a.realtime { format!("real time, {}", a.sweep.wait) } else { "lock-step".to_string() };
    let json = match &a.which {
        Which::Passive { freqs } => passive(a, &spec, freqs, &how)?,
        Which::Active { freqs, method } => active(a, &spec, freqs, *method, &how)?,
        Which::Track { from_hz, to_hz, step_at_s, after_s, threshold_db } => {
            check_freqs(&[*from_hz, *to_hz], a.rate_hz)?;
            if *after_s <= 1.0 {
                return Err(bad_input(anyhow::anyhow!("--after-s must be above 1, got {after_s}")));
            }
            let r = experiment::track(&spec, *from_hz, *to_hz, *step_at_s, *after_s, *threshold_db)?;
            print_track(&r, &spec.under_test.label("adaptive controller"), &how);
            if let Some(p) = &a.csv {
                experiment::write_csv(p, std::slice::from_ref(&r))?;
            }
            serde_json::to_value(&r)?
        }
    };
    let path = dir.join(format!("{name}.json"));
    bridge_runtime::files::write_json(&path, &json)?;
    if let Some(p) = &a.sweep.json {
        bridge_runtime::files::write_json(p, &json)?;
    }
    println!("results: {}", path.display());
    Ok(())
}

fn check_freqs(freqs: &[f64], rate_hz: f64) -> Result<()> {
    if freqs.is_empty() || freqs.iter().any(|f| f * 2.0 >= rate_hz) {
        return Err(bad_input(anyhow::anyhow!("--freqs must be below half of --rate-hz, got {freqs:?}")));
    }
    Ok(())
}

fn passive(a: &ExperimentArgs, spec: &ExperimentSpec, freqs: &[f64], how: &str) -> Result<serde_json::Value> {
    check_freqs(freqs, a.rate_hz)?;
    let records = experiment::passive(spec, freqs)?;
    let what = spec.under_test.label("motor open circuit");
    print_passive(&records, &what, a.amplitude_mm, how);
    if let Some(p) = &a.csv {
        experiment::write_csv(p, &records)?;
    }
    Ok(serde_json::to_value(&records)?)
}

fn print_passive(records: &[PassiveRecord], what: &str, amplitude_mm: f64, how: &str) {
    println!("passive sweep, {what}, X = {amplitude_mm} mm ({how}): apparent stiffness (Figure 20)");
    println!("{:>8} {:>12} {:>16} {:>12}", "freq_hz", "rms_kn_mm", "fundamental_kn_mm", "rms_force_n");
    for r in records {
        println!(
            "{:>8} {:>12.3} {:>16.3} {:>12.1}",
            r.freq_hz,
            r.apparent_stiffness_rms_kn_per_mm,
            r.apparent_stiffness_fundamental_kn_per_mm,
            r.net_force_rms_n
        );
    }
    let at = |f: f64| records.iter().find(|r| r.freq_hz == f).map(|r| r.apparent_stiffness_rms_kn_per_mm);
    if let (Some(s5), Some(s20)) = (at(5.0), at(20.0)) {
        println!(
            "fall of the RMS apparent stiffness from 5 to 20 Hz: {:.1} % (the paper: 40 %)",
            100.0 * (1.0 - s20 / s5)
        );
    }
}

fn active(
    a: &ExperimentArgs,
    spec: &ExperimentSpec,
    freqs: &[f64],
    method: Method,
    how: &str,
) -> Result<serde_json::Value> {
    check_freqs(freqs, a.rate_hz)?;
    let per_point = if method == Method::Both { 2 } else { 1 };
    let bar = crate::terminal::progress((freqs.len() * per_point) as u64, "active");
    let mut records = Vec::new();
    for &f in freqs {
        if method != Method::Adaptive {
            records.push(experiment::active_search(spec, f, &bar)?);
            bar.inc(1);
        }
        if method != Method::Search {
            records.push(experiment::active_adaptive(spec, f, &bar)?);
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    if method != Method::Search {
        let name = spec.under_test.method("adaptive");
        let who = match (&spec.under_test.controller_cmd, &spec.under_test.controller_fmu) {
            (Some(cmd), _) => format!("`{cmd}`"),
            (None, Some(fmu)) => format!("the FMU {}", fmu.display()),
            (None, None) => "our adaptive controller".into(),
        };
        println!("controller under test: {who} (its records: method \"{name}\")");
    }
    print_active(&records, a.mean_torque_nm, a.amplitude_mm, how);
    let agreement = experiment::agreement(&records);
    for g in &agreement {
        println!(
            "{:>8} Hz: {} vs search: amplitude {:+.2} %, phase {:+.2}°",
            g.freq_hz, g.method, g.amplitude_difference_percent, g.phase_difference_deg
        );
    }
    if let Some(r) = records.iter().find(|r| r.freq_hz == 20.0) {
        println!(
            "20 Hz ({}): dynamic torque {:.3} N·m = {:.2} of the loss-free active torque {:.3} N·m (the paper: 0.57 of 1.15)",
            r.method, r.torque_amplitude_nm, r.torque_over_loss_free, r.loss_free_torque_nm
        );
    }
    if let Some(p) = &a.csv {
        experiment::write_csv(p, &records)?;
    }
    if method == Method::Both && agreement.len() != freqs.len() {
        bail!("search and adaptive were compared at {} of {} frequencies", agreement.len(), freqs.len());
    }
    Ok(serde_json::to_value(ActiveReport { records, agreement })?)
}

fn print_active(records: &[ActiveRecord], mean_torque_nm: f64, amplitude_mm: f64, how: &str) {
    println!(
        "active, T0 = {mean_torque_nm} N·m, X = {amplitude_mm} mm ({how}): torque for minimum net force (Figure 21, Table 4)"
    );
    println!(
        "{:>8} {:<9} {:>9} {:>9} {:>10} {:>10} {:>8} {:>8} {:>10}",
        "freq_hz", "method", "torque_nm", "phase_deg", "rms_kn_mm", "fund_kn_mm", "rms_red", "fund_dB", "T/T_lossfree"
    );
    for r in records {
        println!(
            "{:>8} {:<9} {:>9.4} {:>9.2} {:>10.3} {:>10.4} {:>8.2} {:>8.1} {:>10.3}",
            r.freq_hz,
            r.method,
            r.torque_amplitude_nm,
            r.torque_phase_deg,
            r.apparent_stiffness_rms_kn_per_mm,
            r.apparent_stiffness_fundamental_kn_per_mm,
            r.rms_reduction,
            r.fundamental_reduction_db,
            r.torque_over_loss_free
        );
    }
}

fn print_track(r: &TrackReport, what: &str, how: &str) {
    println!("tracking a step from {} to {} Hz at {} s, {what} ({how})", r.from_hz, r.to_hz, r.step_at_s);
    println!("  fundamental before the step: {:.1} dB below the spring alone", r.reduction_before_db);
    println!("  worst period after the step: {:.1} dB", r.worst_after_db);
    match r.reconvergence_s {
        Some(t) => println!("  back to {} dB and stays there {:.3} s after the step", r.threshold_db, t),
        None => println!("  NOT back to {} dB by the end of the run", r.threshold_db),
    }
    println!(
        "  at the end: {:.1} dB, RMS reduction x{:.2}; every period in {}/periods.csv",
        r.reduction_after_db, r.rms_reduction_after, r.dir
    );
}
