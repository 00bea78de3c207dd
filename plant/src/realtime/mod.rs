//! `plant run`: the rig as a real-time process behind the bridge. It owns the clock.
//!
//! Each tick k has a scheduled time t_k = t_0 + k·T:
//! 1. the command answering sample k-1 is due at t_k; it is applied (zero-order hold over the
//!    tick: a one-sample delay, like a digital drive). If it has not arrived by t_k, that is a
//!    deadline miss: counted, flagged in sample k, the last command held; after
//!    `safe_after_misses` misses in a row the plant holds its safe torque until the controller
//!    answers on time again (an *outage*);
//! 2. the model advances one period: as soon as the answer is there, ahead of t_k, so that
//! 3. sample k is released at t_k exactly, stamped with t_k (its *scheduled* time: lateness shows
//!    up in the round trip instead of being hidden).
//!
//! A *stall* (the process woke more than ten periods after t_k: it was stopped, or the host
//! paused it) is not replayed as a burst of past ticks: the schedule moves on to the next period
//! boundary, the skipped slots are counted (`stalls`, `stalled_ticks`, `stall_s`) and the next
//! sample is flagged `STALLED`. The model resumes from its state (it held still too).
//!
//! Between ticks the plant polls the command subscriber and stamps each arrival; a command that
//! arrives after its deadline is counted late and never applied out of order. In lock-step the
//! plant instead waits for each answer and goes on at once, as fast as the two processes allow.
//! The loop allocates nothing of its own, takes no lock and does no I/O: a watchdog thread
//! reports outages and dead controllers from atomics, and files are written after the loop.
//!
//! - [`plant_loop`]: the loop as a type (handshake, tick, drain, finish).
//! - [`intake`]: the command intake (polling, stamping, on time or late, the schedule).
//! - [`accounts`]: the run's counts, histograms and sample times.
//! - [`hold`]: what the drive holds between commands, and when it holds its safe torque.
//! - [`force_meter`]: the force and torque measures, whole run and period by period.
//! - [`recorder`]: the writer of the run's recording (`--record F.mcap`), off the loop's thread.
//! - [`watchdog`]: the thread that reports outages and dead controllers.
//! - [`tick_log`]: the per-tick log and its interval log.
//! - [`knobs`]: the parameters live tuning changes (`hil tune`), applied at a tick boundary.

mod accounts;
mod changes;
mod force_meter;
mod handshake;
pub mod hold;
mod intake;
#[cfg(test)]
mod intake_properties;
pub mod knobs;
mod plant_loop;
pub mod recorder;
mod tick_log;
mod watchdog;

use std::path::PathBuf;

use bridge::pacing::WaitMode;
use bridge::sample::ChannelDigest;
use bridge::summary::PlantSummary;
use bridge::{BridgeError, Namespace, PlantEnd};

use crate::{Excitation, Params};
use accounts::Accounts;
use plant_loop::PlantLoop;

pub use handshake::RUN_BEGAN;
pub use tick_log::{MAX_TICK_LOG, ROUND_TRIP_HLOG, TICK_LOG, TICK_MISS, TICK_NONE};

/// The most periods the period log (`periods.csv`) holds, preallocated; a longer run counts the
/// rest (`periods_dropped`) instead of logging them.
pub const MAX_PERIOD_LOG: usize = 1 << 20;

/// The periods an endless run's period log holds, and the most a run's holds beyond its own
/// at its starting frequencies (room for a frequency raised live).
pub const ENDLESS_PERIOD_LOG: usize = 100_000;

/// The torque the plant holds while the controller is absent or silent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SafeTorque {
    /// This torque, N·m.
    Fixed(f64),
    /// The mean of the recent commands (zero dynamic torque: a preload stays, its sine stops).
    HoldMean,
}

/// How the plant runs.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Services' namespace.
    pub namespace: Namespace,
    /// Tick rate, Hz (sets the model's step also in lock-step).
    pub rate_hz: f64,
    /// Ticks to run (`None`: until SIGINT/SIGTERM).
    pub ticks: Option<u64>,
    /// Wait for every command instead of keeping time.
    pub lockstep: bool,
    /// Wait mode between ticks.
    pub wait: WaitMode,
    /// `hybrid`'s spin margin, ns.
    pub spin_margin_ns: u64,
    /// Torque held when no controller answers.
    pub safe_torque: SafeTorque,
    /// Misses in a row after which the safe torque is held.
    pub safe_after_misses: u64,
    /// Commands beyond ±this are refused as out of range, N·m.
    pub command_limit_nm: f64,
    /// Settling time before the force is measured, s.
    pub settle_s: f64,
    /// How long to wait for a controller before the first tick (`None`: forever), s.
    pub start_timeout_s: Option<f64>,
    /// How long to wait for late answers after the last tick, ns.
    pub drain_ns: u64,
    /// After the end-of-run marker, how long to wait for the samples' subscribers to leave, ns.
    pub end_linger_ns: u64,
    /// Lock-step: how long to wait for one answer before giving up, ns.
    pub lockstep_timeout_ns: u64,
    /// Folder for the `.hgrm` histogram files (written after the loop).
    pub out_dir: Option<PathBuf>,
    /// Also write [`TICK_LOG`] into `out_dir`: one word per tick (needs `ticks`).
    pub tick_log: bool,
    /// End the run with [`RunError::OutsideEnvelope`] at the first tick outside the model's
    /// envelope (else such ticks are flagged and counted).
    pub stop_outside_envelope: bool,
    /// Faults to inject ([`crate::faults`]).
    pub faults: Option<crate::faults::Faults>,
    /// Record the run into an MCAP file ([`recorder`]).
    pub record: Option<recorder::RecorderConfig>,
    /// The parameters live tuning may change in this run ([`knobs::specs`]).
    pub parameters: Vec<bridge::params::ParamSpec>,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The transport failed.
    #[error(transparent)]
    Bridge(#[from] BridgeError),
    /// A result file could not be written.
    #[error(transparent)]
    File(#[from] bridge_runtime::files::FileError),
    /// The recording could not start.
    #[error(transparent)]
    Record(#[from] recorder::RecorderError),
    /// No controller came.
    #[error("no controller connected in namespace {namespace} within {seconds} s")]
    NoController {
        /// The namespace.
        namespace: String,
        /// The time waited.
        seconds: f64,
    },
    /// The model left its envelope and the run was asked to stop there.
    #[error(
        "the model left its envelope at tick {tick} ({sim_time_s:.4} s): a line pressure beyond the sensors' range, a force beyond the load cell's or a non-finite state"
    )]
    OutsideEnvelope {
        /// The tick.
        tick: u64,
        /// Its simulated time, s.
        sim_time_s: f64,
    },
    /// SIGINT or SIGTERM came while the loop waited (a clean stop, not a failure).
    #[error("interrupted")]
    Interrupted,
    /// In lock-step the controller stopped answering.
    #[error("lock-step: no answer to sample {seq} within {seconds} s (controller gone?)")]
    LockstepSilence {
        /// The sample unanswered.
        seq: u64,
        /// The time waited.
        seconds: f64,
    },
}

/// Runs the plant behind the bridge until its ticks are done or a signal stops it.
///
/// A failed run still has its summary: what was counted until then, with `error` set
/// ([`RunFailure`]).
pub fn run(
    params: &Params,
    excitation: Excitation,
    cfg: &RunConfig,
    notes: Vec<String>,
) -> Result<PlantSummary, Box<RunFailure>> {
    let before_the_loop =
        |error: RunError, notes| RunFailure::new(error, summary(cfg, 0.0, &Accounts::new(), 0, 0.0, notes));
    let end = match PlantEnd::open(&cfg.namespace, cfg.wait) {
        Ok(end) => end,
        Err(e) => return Err(before_the_loop(e.into(), notes)),
    };
    let mut plant_loop = match PlantLoop::handshake(&end, params, excitation, cfg) {
        Ok(Some(l)) => l,
        Ok(None) => return Ok(summary(cfg, 0.0, &Accounts::new(), 0, 0.0, notes)),
        Err(e) => return Err(before_the_loop(e, notes)),
    };
    let failure = ticks(&mut plant_loop).err();
    if failure.is_some() {
        // The controller is told the run is over (its error, if any, is the run's second).
        let _ = plant_loop.end_of_run();
    }
    let summary = plant_loop.finish(notes);
    linger(&end, cfg.end_linger_ns);
    let summary = summary?;
    match failure {
        Some(error) => Err(RunFailure::new(error, summary)),
        None => Ok(summary),
    }
}

/// Keeps the samples' service open until its observers have left, at most `linger_ns` (or a
/// signal): a subscriber connects to the plant's samples only while the plant is there, so an
/// observer starved for the whole run would otherwise find neither its samples nor the end.
fn linger(end: &PlantEnd, linger_ns: u64) {
    let until = bridge::clock::now_ns().saturating_add(linger_ns);
    while end.observers() > 0 && bridge::clock::now_ns() < until && !bridge::signal::termination_requested() {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// Every tick of the run, then the drain.
fn ticks(plant_loop: &mut PlantLoop<'_>) -> Result<(), RunError> {
    while plant_loop.running() {
        match plant_loop.tick() {
            Ok(()) => {}
            // SIGINT or SIGTERM while waiting for a lock-step answer: a clean stop.
            Err(RunError::Interrupted) => break,
            Err(e) => return Err(e),
        }
    }
    plant_loop.drain()
}

/// A failed run: why, and what it had counted until then (its summary, `error` set).
#[derive(Debug)]
pub struct RunFailure {
    /// Why it failed.
    pub error: RunError,
    /// Its summary.
    pub summary: PlantSummary,
}

impl RunFailure {
    fn new(error: RunError, mut summary: PlantSummary) -> Box<Self> {
        summary.error = Some(bridge::summary::error_chain(&error));
        Box::new(Self { error, summary })
    }
}

/// The summary of `cycles` ticks from the accounts (the force, the digest and the schedule are
/// the loop's to add).
fn summary(
    cfg: &RunConfig,
    sim_time_s: f64,
    a: &Accounts,
    cycles: u64,
    duration_s: f64,
    notes: Vec<String>,
) -> PlantSummary {
    let tick_s = 1.0 / cfg.rate_hz;
    PlantSummary {
        namespace: cfg.namespace.to_string(),
        pid: std::process::id(),
        rate_hz: cfg.rate_hz,
        lockstep: cfg.lockstep,
        wait: cfg.wait.to_string(),
        duration_s,
        sim_time_s,
        cycles,
        samples_sent: cycles,
        samples_undelivered: a.undelivered,
        commands_received: a.commands_received,
        on_time_commands: a.on_time,
        deadline_misses: a.misses,
        late_commands: a.late,
        rejected_commands: a.rejected,
        duplicate_commands: a.duplicates,
        command_restarts: a.command_restarts,
        lost_commands: a.lost,
        safe_state_ticks: a.safe_ticks,
        outages: a.outages,
        broken_s: a.broken_ticks as f64 * tick_s,
        longest_outage_s: a.longest_outage_ticks as f64 * tick_s,
        controller_deaths: 0,
        lockstep_steps_per_s: (cfg.lockstep && duration_s > 0.0).then(|| cycles as f64 / duration_s),
        transport: String::new(),
        legs_left_out: 0,
        channels_digest: format!("{:016x}", ChannelDigest::default().0),
        saturated_ticks: a.saturated_ticks,
        peak_torque_nm: a.peak_torque_nm,
        envelope_ticks: a.envelope_ticks,
        stalls: a.stalls,
        stalled_ticks: a.stalled_ticks,
        stall_s: a.stalled_ticks as f64 * tick_s,
        samples_withheld: 0,
        faults: None,
        latency_ns: a.histograms.latency(),
        force: None,
        periods_recorded: 0,
        periods_dropped: 0,
        timeline: Vec::new(),
        parameter_changes: Vec::new(),
        parameter_changes_not_listed: 0,
        parameter_requests_refused: 0,
        parameter_replies_lost: 0,
        recording: None,
        first_tick_ns: None,
        period_ns: None,
        stall_log: Vec::new(),
        notes,
        error: None,
    }
}
