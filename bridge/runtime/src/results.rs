//! The results files of the bench's experiments and sweeps, one definition for the writer
//! (`hil experiment`, `hil margin`) and every reader (`viz experiment`, the tests, scripts):
//! `passive.json` (a list of [`PassiveRecord`]), `active.json` ([`ActiveReport`]), `track.json`
//! ([`TrackReport`]) and `margin.json` ([`MarginReport`]). A file read back is read as its type,
//! so that a field renamed on one side is an error naming it, not a plot with nothing in it.

use serde::{Deserialize, Serialize};

/// One point of the passive sweep (Figure 20).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PassiveRecord {
    /// Excitation frequency, Hz.
    pub freq_hz: f64,
    /// What drove the motor: `open-circuit` (ours, 0 N·m: the paper's passive isolator) or
    /// `controller-cmd` / `controller-fmu` (the user's command or FMU, in its place); empty in a
    /// file written before records said so.
    #[serde(default)]
    pub method: String,
    /// The user's command line, when it drove the run.
    pub controller_cmd: Option<String>,
    /// The FMU under test (`hil experiment --controller-fmu`), when it drove the run; absent in
    /// an older file.
    #[serde(default)]
    pub controller_fmu: Option<std::path::PathBuf>,
    /// √2·RMS(F_Ne − mean)/X, kN/mm.
    pub apparent_stiffness_rms_kn_per_mm: f64,
    /// |F_Ne at f|/X, kN/mm.
    pub apparent_stiffness_fundamental_kn_per_mm: f64,
    /// RMS of the net force, N.
    pub net_force_rms_n: f64,
    /// Deadline misses of the run (0 in lock-step).
    pub deadline_misses: u64,
}

/// One point of the active experiment (Figure 21, Table 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ActiveRecord {
    /// Excitation frequency, Hz.
    pub freq_hz: f64,
    /// `search` (the paper's procedure, our sine controller), `adaptive` (our adaptive
    /// controller's converged torque), `controller-cmd` or `controller-fmu` (the user's
    /// command's or FMU's).
    pub method: String,
    /// The user's command line, on its records.
    pub controller_cmd: Option<String>,
    /// The FMU under test (`hil experiment --controller-fmu`), when it drove the run; absent in
    /// an older file.
    #[serde(default)]
    pub controller_fmu: Option<std::path::PathBuf>,
    /// Dynamic torque amplitude, N·m.
    pub torque_amplitude_nm: f64,
    /// Its phase relative to x, degrees.
    pub torque_phase_deg: f64,
    /// √2·RMS(F_Ne − mean)/X, kN/mm.
    pub apparent_stiffness_rms_kn_per_mm: f64,
    /// |F_Ne at f|/X, kN/mm.
    pub apparent_stiffness_fundamental_kn_per_mm: f64,
    /// Spring alone RMS / net force RMS.
    pub rms_reduction: f64,
    /// Spring alone fundamental / net force fundamental.
    pub fundamental_reduction: f64,
    /// The same, dB.
    pub fundamental_reduction_db: f64,
    /// (D/A)·k·X: the torque of a loss-free purely active system, N·m.
    pub loss_free_torque_nm: f64,
    /// torque_amplitude_nm / loss_free_torque_nm.
    pub torque_over_loss_free: f64,
    /// Runs (processes pairs) this point took.
    pub runs: u32,
}

/// The search against the controller under test (adaptive, or the user's) at one frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Agreement {
    /// Excitation frequency, Hz.
    pub freq_hz: f64,
    /// The method compared with the search (`adaptive`, `controller-cmd` or `controller-fmu`;
    /// empty in an older file).
    #[serde(default)]
    pub method: String,
    /// (controller − search) / search amplitude, %.
    pub amplitude_difference_percent: f64,
    /// controller − search phase, degrees.
    pub phase_difference_deg: f64,
}

/// The tracking experiment's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrackReport {
    /// What tracked the step: `adaptive` (ours), `controller-cmd` or `controller-fmu` (the
    /// user's command or FMU; empty in an older file).
    #[serde(default)]
    pub method: String,
    /// The user's command line, when it drove the run.
    pub controller_cmd: Option<String>,
    /// The FMU under test (`hil experiment --controller-fmu`), when it drove the run; absent in
    /// an older file.
    #[serde(default)]
    pub controller_fmu: Option<std::path::PathBuf>,
    /// Frequency before the step, Hz.
    pub from_hz: f64,
    /// Frequency after the step, Hz.
    pub to_hz: f64,
    /// Time of the step, s.
    pub step_at_s: f64,
    /// Fundamental reduction before the step (its last second), dB.
    pub reduction_before_db: f64,
    /// Worst fundamental reduction of a period after the step, dB.
    pub worst_after_db: f64,
    /// From the step until every later period is at least `threshold_db` below the spring, s.
    pub reconvergence_s: Option<f64>,
    /// The threshold, dB.
    pub threshold_db: f64,
    /// Fundamental reduction over the last second, dB.
    pub reduction_after_db: f64,
    /// Net force RMS reduction at the end of the run.
    pub rms_reduction_after: f64,
    /// The run's folder (periods.csv has every period).
    pub dir: String,
}

/// One value of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MarginPoint {
    /// The swept value.
    pub value: f64,
    /// Spring alone RMS / net force RMS, over the measured periods.
    pub rms_reduction: f64,
    /// Spring alone fundamental / net force fundamental, over the measured periods.
    pub fundamental_reduction: f64,
    /// Whether the fundamental over the measured periods is below the threshold.
    pub converged: bool,
    /// From the start until the mean fundamental of every later window of `measure_periods`
    /// periods is below the threshold, s (none if it did not converge).
    pub converge_s: Option<f64>,
    /// The largest |torque| the drive applied, N·m.
    pub peak_torque_nm: f64,
    /// The run's folder.
    pub dir: String,
}

/// The sweep's result (`margin.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MarginReport {
    /// `delay_ms`, `jitter_ms`, `drop` or `noise`.
    pub dimension: String,
    /// The noise's channel, for `noise`.
    pub channel: Option<String>,
    /// Excitation frequency, Hz.
    pub freq_hz: f64,
    /// Excitation amplitude, mm.
    pub amplitude_mm: f64,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Lock-step or on the clock.
    pub lockstep: bool,
    /// The convergence threshold, a fraction of k·X.
    pub threshold: f64,
    /// Length of each run, s.
    pub run_s: f64,
    /// The controller under test: `adaptive` and its flags, or the user's command or FMU.
    pub controller: String,
    /// The largest swept value before the first that does not converge (none if the first
    /// does not).
    pub margin: Option<f64>,
    /// Whether every value converged (the margin is beyond the sweep).
    pub margin_beyond_sweep: bool,
    /// For a delay sweep of our adaptive controller: the margin its update law predicts.
    pub theory: Option<DelayTheory>,
    /// Every value.
    pub points: Vec<MarginPoint>,
}

/// The delay margin the update law predicts (module docs), from the secondary path measured on
/// the model in process at the run's operating point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DelayTheory {
    /// |Ĝ|, the controller's estimate held (identification 0), N/(N·m).
    pub path_model_amplitude: f64,
    /// Its phase, degrees.
    pub path_model_phase_deg: f64,
    /// |G|, measured on the model about the cancelling torque, N/(N·m).
    pub path_measured_amplitude: f64,
    /// Its phase, degrees.
    pub path_measured_phase_deg: f64,
    /// ρ = |G/Ĝ|.
    pub ratio: f64,
    /// φ0 = arg(G/Ĝ), degrees.
    pub phase_error_deg: f64,
    /// The step size μ.
    pub gain: f64,
    /// acos(μ·ρ/2), degrees: the phase the delay may add to φ0's side.
    pub limit_deg: f64,
    /// (φ0 + acos(μ·ρ/2)) / (360·f), ms: with Ĝ held, converges below it.
    pub margin_ms: f64,
}

/// `hil experiment active`'s file: every record, and the search against the controller under
/// test at each frequency both ran at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ActiveReport {
    /// The records, search and controller under test.
    pub records: Vec<ActiveRecord>,
    /// The comparisons.
    pub agreement: Vec<Agreement>,
}
