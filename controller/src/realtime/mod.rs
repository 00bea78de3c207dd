//! The runner of a control law behind the bridge (`controller run`, [`crate::serve`]): it answers
//! the newest sensor sample with one command, stamped with its receive and send times, and
//! accounts for every sample.

mod accounts;
mod timing;

use std::path::PathBuf;
use std::time::Duration;

use bridge::clock;
use bridge::pacing::{Pacer, WaitMode};
use bridge::sample::{Command, SensorSample, command_flags, sensor_flags};
use bridge::summary::{ControllerLatency, ControllerSummary};
use bridge::{BridgeError, ControllerEnd, Namespace};
use bridge_runtime::latency::LatencyHistogram;
use bridge_runtime::parameter_services::ParamServer;
use bridge_runtime::registry::PeerState;
use bridge_runtime::tuning::Tuning;

use crate::law::{ControlLaw, Guard, LawParams};
use accounts::SampleAccounts;
use timing::Timing;

/// What to do when the plant ends its run (`--on-plant-end`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnPlantEnd {
    /// Wait for the next plant run.
    Wait,
    /// Exit with the summary.
    Exit,
}

/// How the controller runs.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Services' namespace.
    pub namespace: Namespace,
    /// Wait mode.
    pub wait: WaitMode,
    /// `hybrid`'s spin margin, ns.
    pub spin_margin_ns: u64,
    /// What to do at the plant's end of run.
    pub on_plant_end: OnPlantEnd,
    /// Folder for the `.hgrm` files.
    pub out_dir: Option<PathBuf>,
    /// After this long without a sample the controller asks the node registry whether the
    /// plant is still there, ns.
    pub plant_timeout_ns: u64,
}

/// A failed run: why, and what it had counted until then (its summary, `error` set).
#[derive(Debug)]
pub struct RunFailure {
    /// Why it failed.
    pub error: RunError,
    /// Its summary.
    pub summary: ControllerSummary,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The transport failed.
    #[error(transparent)]
    Bridge(#[from] BridgeError),
    /// The histograms could not be written (after the loop).
    #[error("the controller's histograms could not be written")]
    Histograms(#[source] bridge_runtime::files::FileError),
    /// The control law cannot go on ([`ControlLaw::failure`]).
    #[error("the control law failed: {0}")]
    Law(String),
}

/// Whether the loop goes on.
#[derive(PartialEq, Eq)]
enum Flow {
    Continue,
    Exit,
}

/// The controller's loop: wait, drain the samples that came, answer the newest, watch for a
/// silent or dead plant.
struct ControllerLoop<'a, L: ControlLaw> {
    cfg: &'a RunConfig,
    end: ControllerEnd,
    law: L,
    guard: Guard,
    pacer: Pacer,
    accounts: SampleAccounts,
    compute: LatencyHistogram,
    sensor_leg: LatencyHistogram,
    timing: Timing,
    last_arrival: u64,
    /// When the node registry was last asked about a silent plant (none: not silent).
    silence_checked_at: Option<u64>,
    /// Whether the law was told a run started ([`ControlLaw::run_started`]) and not yet that
    /// it ended.
    in_run: bool,
    /// Live tuning: the parameter service and the changes applied.
    tuning: Tuning,
    /// A replay's backlog sample ([`sensor_flags::BACKLOG`]) that ended a drain: never
    /// answered, it waits for the newer one that follows it.
    held: Option<(SensorSample, u64)>,
}

impl<L: ControlLaw> ControllerLoop<'_, L> {
    /// Tells the law its run ended, once.
    fn end_law_run(&mut self) {
        if std::mem::take(&mut self.in_run) {
            self.law.run_ended();
        }
    }

    /// Idles in the wait mode until a sample may be there.
    #[inline]
    fn idle(&self) -> Result<(), BridgeError> {
        match self.cfg.wait {
            WaitMode::Spin => std::hint::spin_loop(),
            WaitMode::Hybrid => {
                if let Some(next) = self.timing.next_expected() {
                    self.pacer.idle_towards(next, clock::now_ns());
                }
            }
            WaitMode::Block => self.end.wait_for_sample(Duration::from_millis(100))?,
        }
        Ok(())
    }

    /// Takes every sample waiting: a fresh one is answered at once, else the newest is kept for
    /// an answer after the drain (the others are skipped, counted). A replay's backlog sample
    /// is never fresh, and one that ends the drain is held for the next drain.
    #[inline]
    fn drain(&mut self) -> Result<(Flow, Option<(SensorSample, u64)>), BridgeError> {
        let mut newest: Option<(SensorSample, u64)> = self.held.take();
        while let Some(s) = self.end.receive_sample()? {
            let rx = clock::now_ns();
            if s.flags & sensor_flags::END_OF_RUN != 0 {
                self.accounts.end_of_run(s.seq);
                self.timing = Timing::default();
                self.end_law_run();
                // The run is over: an answer now would reach a plant no longer listening.
                if newest.take().is_some() {
                    self.accounts.skipped += 1;
                }
                if self.cfg.on_plant_end == OnPlantEnd::Exit {
                    return Ok((Flow::Exit, None));
                }
                continue;
            }
            if s.flags & sensor_flags::HANDSHAKE != 0 {
                // The plant waits for us before its clock starts: say we are here.
                self.end.send(&Command { flags: command_flags::HANDSHAKE, ..Command::default() })?;
                // A plant restarted without its end marker: the old run is over.
                if self.accounts.run_sent > 0 {
                    self.end_law_run();
                }
                if !std::mem::replace(&mut self.in_run, true) {
                    self.law.run_started();
                }
                self.accounts.handshaken = true;
                self.accounts.run_sent = 0;
                self.accounts.samples.reset(); // a new run, whatever became of the last
                continue;
            }
            self.accounts.received += 1;
            if !self.accounts.sequence(s.seq) {
                continue;
            }
            let backlog = s.flags & sensor_flags::BACKLOG != 0;
            if newest.is_none() && !backlog && self.timing.fresh(&s, rx) {
                self.answer_on_time(&s, rx)?;
                continue;
            }
            if newest.replace((s, rx)).is_some() {
                self.accounts.skipped += 1;
            }
        }
        if newest.is_some_and(|(s, _)| s.flags & sensor_flags::BACKLOG != 0) {
            self.held = newest.take();
        }
        Ok((Flow::Continue, newest))
    }

    /// Silence in the middle of a run: is the plant still there? (No sample is due, so this I/O
    /// delays nothing.)
    fn check_silence(&mut self) -> Result<Flow, BridgeError> {
        let Some(seq) = self.accounts.samples.last() else { return Ok(Flow::Continue) };
        let (now, timeout) = (clock::now_ns(), self.cfg.plant_timeout_ns);
        // Asked again every timeout: a plant alive but silent (stopped) may die later.
        if now - self.last_arrival <= timeout || self.silence_checked_at.is_some_and(|t| now - t <= timeout) {
            return Ok(Flow::Continue);
        }
        let first = self.silence_checked_at.replace(now).is_none();
        let state = bridge_runtime::registry::peer_state(&self.cfg.namespace, "plant")?;
        if state == PeerState::Alive {
            if first {
                println!("controller: plant silent after sample {seq}");
            }
            return Ok(Flow::Continue);
        }
        let how = if state == PeerState::Dead { "died" } else { "is gone" };
        println!("controller: the plant {how} after sample {seq} (no end of run)");
        self.accounts.plant_losses += 1;
        self.accounts.samples.reset();
        self.held = None;
        self.end_law_run();
        self.timing = Timing::default();
        if self.cfg.on_plant_end == OnPlantEnd::Exit {
            return Ok(Flow::Exit);
        }
        println!("controller: waiting for a plant in namespace {}", self.cfg.namespace);
        Ok(Flow::Continue)
    }

    /// Between samples, now and then: takes the parameter requests waiting.
    #[inline]
    fn look_for_tuning(&mut self) {
        let next_tick = self.accounts.samples.last().map_or(0, |s| s + 1);
        self.tuning.look_if_due(&LawParams(&mut self.law), next_tick, clock::now_ns());
    }

    /// Answers a sample received at `rx` and learns its timing.
    #[inline]
    fn answer_on_time(&mut self, s: &SensorSample, rx: u64) -> Result<(), BridgeError> {
        self.last_arrival = rx;
        self.silence_checked_at = None;
        self.answer(s, rx)?;
        self.timing.observe(s, rx);
        Ok(())
    }

    /// One command for one sample, numbered and stamped.
    #[inline]
    fn answer(&mut self, sample: &SensorSample, rx: u64) -> Result<(), BridgeError> {
        self.tuning.apply_due(&mut LawParams(&mut self.law), sample.seq);
        let demand = self.guard.answer(&mut self.law, sample);
        if demand.flags & command_flags::OUTPUT_LIMITED != 0 {
            self.accounts.limited += 1;
        }
        let command = Command {
            answers_seq: sample.seq,
            seq: self.accounts.run_sent,
            torque_demand_nm: demand.torque_nm,
            receive_time_ns: rx,
            send_time_ns: clock::now_ns(),
            flags: demand.flags,
            reserved: 0,
        };
        self.end.send(&command)?;
        self.tuning.answer_applied();
        self.accounts.sent += 1;
        self.accounts.run_sent += 1;
        self.compute.record(command.send_time_ns.saturating_sub(rx));
        self.sensor_leg.record(rx.saturating_sub(sample.send_time_ns));
        Ok(())
    }

    /// Writes the histograms and returns the summary, `error` set when the run or the files
    /// failed.
    fn finish(self, notes: Vec<String>, failure: Option<RunError>) -> Result<ControllerSummary, Box<RunFailure>> {
        let written = match &self.cfg.out_dir {
            Some(dir) => bridge_runtime::latency::write_hgrm_files(
                dir,
                &[("controller_compute.hgrm", &self.compute), ("controller_sensor_leg.hgrm", &self.sensor_leg)],
            ),
            None => Ok(()),
        };
        let summary = self.summary(notes);
        match failure.or(written.err().map(RunError::Histograms)) {
            None => Ok(summary),
            Some(error) => {
                let summary = ControllerSummary { error: Some(bridge::summary::error_chain(&error)), ..summary };
                Err(Box::new(RunFailure { error, summary }))
            }
        }
    }

    fn summary(&self, notes: Vec<String>) -> ControllerSummary {
        let a = &self.accounts;
        let (fmu_errors, fmu_last_error) = self.law.errors();
        ControllerSummary {
            namespace: self.cfg.namespace.to_string(),
            pid: std::process::id(),
            mode: self.law.name().to_string(),
            wait: self.cfg.wait.to_string(),
            samples_received: a.received,
            samples_lost: a.lost,
            samples_before_join: a.before_join,
            samples_skipped: a.skipped,
            samples_duplicate: a.duplicates,
            commands_sent: a.sent,
            inputs_rejected: self.guard.inputs_rejected,
            outputs_limited: a.limited,
            demands_refused: self.guard.demands_refused,
            plant_runs: a.plant_runs,
            end_markers: a.end_markers,
            plant_losses: a.plant_losses,
            parameter_changes: self.tuning.changes(self.law.parameters()),
            parameter_changes_not_listed: self.tuning.not_listed,
            parameter_requests_refused: self.tuning.refused,
            parameter_replies_lost: self.tuning.replies_lost,
            fmu_errors,
            fmu_last_error,
            // The node registry, read once at the end (the relay outlives the run's last
            // message by a few hundred ms).
            transport: bridge_runtime::registry::loop_transport(&self.cfg.namespace).to_string(),
            latency_ns: ControllerLatency {
                compute: self.compute.percentiles(),
                sensor_leg: self.sensor_leg.percentiles(),
            },
            notes,
            error: None,
        }
    }
}

/// Runs a control law behind the bridge until a signal (or the plant's end of run, with
/// [`OnPlantEnd::Exit`]).
///
/// A failed run still has its summary: what was counted until then, with `error` set.
pub fn run<L: ControlLaw>(law: L, cfg: &RunConfig, notes: Vec<String>) -> Result<ControllerSummary, Box<RunFailure>> {
    let opened = ControllerEnd::open(&cfg.namespace, cfg.wait)
        .and_then(|end| Ok((ParamServer::controller(&end, &cfg.namespace)?, end)));
    let (server, end) = match opened {
        Ok(both) => both,
        Err(e) => {
            let error = RunError::from(e);
            let summary = ControllerSummary {
                namespace: cfg.namespace.to_string(),
                pid: std::process::id(),
                mode: law.name().to_string(),
                wait: cfg.wait.to_string(),
                notes,
                error: Some(bridge::summary::error_chain(&error)),
                ..ControllerSummary::default()
            };
            return Err(Box::new(RunFailure { error, summary }));
        }
    };
    if !end.plant_present() {
        println!("controller: waiting for a plant in namespace {}", cfg.namespace);
    }
    let mut l = ControllerLoop {
        cfg,
        end,
        law,
        guard: Guard::default(),
        pacer: Pacer { mode: cfg.wait, margin_ns: cfg.spin_margin_ns },
        accounts: SampleAccounts::default(),
        compute: LatencyHistogram::new(),
        sensor_leg: LatencyHistogram::new(),
        timing: Timing::default(),
        last_arrival: clock::now_ns(),
        silence_checked_at: None,
        in_run: false,
        tuning: Tuning::new(server),
        held: None,
    };
    let failure = serve(&mut l).err();
    l.end_law_run();
    l.finish(notes, failure)
}

/// The loop, until a signal, the plant's end (with [`OnPlantEnd::Exit`]) or the law's failure.
fn serve<L: ControlLaw>(l: &mut ControllerLoop<'_, L>) -> Result<(), RunError> {
    // Spinning, the checks that read the clock are made every few polls only: a poll between
    // samples is then a receive, and the next sample is seen sooner.
    let every = if l.cfg.wait == WaitMode::Spin { LOOK_EVERY } else { 1 };
    let mut polls = 0u32;
    while !bridge::signal::termination_requested() {
        l.idle()?;
        let (flow, newest) = l.drain()?;
        if flow == Flow::Exit {
            break;
        }
        polls = polls.wrapping_add(1);
        let look = polls.is_multiple_of(every);
        match newest {
            Some((s, rx)) => l.answer_on_time(&s, rx)?,
            None if look && l.check_silence()? == Flow::Exit => break,
            None => {}
        }
        if let Some(why) = l.law.failure() {
            return Err(RunError::Law(why));
        }
        if look {
            l.look_for_tuning();
        }
    }
    Ok(())
}

/// A spinning loop's polls between its checks of silence and of tuning requests.
const LOOK_EVERY: u32 = 64;
