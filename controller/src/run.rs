//! `controller run`: the controller behind the bridge. It answers the newest sensor sample with
//! one command, stamped with its receive and send times, and accounts for every sample.

use std::path::PathBuf;
use std::time::Duration;

use bridge::clock;
use bridge::latency::LatencyHistogram;
use bridge::pacing::{Pacer, WaitMode};
use bridge::sample::{Command, SensorSample, command_flags, sensor_flags};
use bridge::service::PeerState;
use bridge::summary::{ControllerLatency, ControllerSummary};
use bridge::{BridgeError, ControllerEnd, Namespace};

use crate::Controller;

/// What to do when the plant ends its run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The transport failed.
    #[error(transparent)]
    Bridge(#[from] BridgeError),
    /// A histogram file could not be written.
    #[error(transparent)]
    File(#[from] bridge::latency::FileError),
}

struct Books {
    received: u64,
    lost: u64,
    before_join: u64,
    skipped: u64,
    sent: u64,
    limited: u64,
    plant_runs: u64,
    end_markers: u64,
    plant_losses: u64,
    last_seq: Option<u64>,
    /// This controller answered the plant's handshake, so it was there from sample 0 on.
    handshaken: bool,
    compute: LatencyHistogram,
    sensor_leg: LatencyHistogram,
}

impl Books {
    /// Accounts one received sample's sequence number.
    fn sequence(&mut self, seq: u64) {
        match self.last_seq {
            None => {
                self.plant_runs += 1;
                // Joined during the run, or there from the start and the first ones overflowed.
                if std::mem::take(&mut self.handshaken) {
                    self.lost += seq;
                } else {
                    self.before_join += seq;
                }
            }
            Some(last) if seq > last + 1 => self.lost += seq - last - 1,
            Some(last) if seq <= last => {
                // A new plant run (the plant restarted and counts from 0 again).
                self.plant_runs += 1;
                self.before_join += seq;
            }
            Some(_) => {}
        }
        self.last_seq = Some(seq);
    }
}

/// When samples come: the plant's period and the least transport delay seen, on this clock.
#[derive(Default)]
struct Timing {
    previous: Option<SensorSample>,
    period_ns: u64,
    least_offset_ns: Option<i64>,
}

impl Timing {
    /// Learns from a sample received at `rx`.
    fn observe(&mut self, s: &SensorSample, rx: u64) {
        if let Some(p) = self.previous
            && s.seq > p.seq
        {
            self.period_ns = s.tick_time_ns.saturating_sub(p.tick_time_ns) / (s.seq - p.seq);
        }
        self.previous = Some(*s);
        let offset = rx as i64 - s.tick_time_ns as i64;
        self.least_offset_ns = Some(self.least_offset_ns.map_or(offset, |o| o.min(offset)));
    }

    /// When the next sample is due here: the plant's schedule (tick time + period) moved onto
    /// this clock by the least delay seen, so a late wake-up does not push the next one later
    /// (and no shared clock is assumed).
    fn next_expected(&self) -> Option<u64> {
        match (self.previous, self.least_offset_ns) {
            (Some(p), Some(o)) if self.period_ns > 0 => {
                Some((p.tick_time_ns as i64 + self.period_ns as i64 + o).max(0) as u64)
            }
            _ => None,
        }
    }

    /// Whether a sample received at `rx` came on schedule (within half a period), so no older
    /// one can be waiting behind it: it is answered at once, without draining the buffer first.
    fn fresh(&self, s: &SensorSample, rx: u64) -> bool {
        match self.least_offset_ns {
            Some(o) if self.period_ns > 0 => rx as i64 - s.tick_time_ns as i64 - o < (self.period_ns / 2) as i64,
            _ => false,
        }
    }
}

/// Runs the controller until a signal (or the plant's end of run, with [`OnPlantEnd::Exit`]).
pub fn run(mut controller: Controller, cfg: &RunConfig, notes: Vec<String>) -> Result<ControllerSummary, RunError> {
    let end = ControllerEnd::open(&cfg.namespace, cfg.wait == WaitMode::Block)?;
    let pacer = Pacer { mode: cfg.wait, margin_ns: cfg.spin_margin_ns };
    let mut books = Books {
        received: 0,
        lost: 0,
        before_join: 0,
        skipped: 0,
        sent: 0,
        limited: 0,
        plant_runs: 0,
        end_markers: 0,
        plant_losses: 0,
        last_seq: None,
        handshaken: false,
        compute: LatencyHistogram::new(),
        sensor_leg: LatencyHistogram::new(),
    };
    if !end.plant_present() {
        println!("controller: waiting for a plant in namespace {}", cfg.namespace);
    }
    let mut timing = Timing::default();
    let mut last_arrival = clock::now_ns();
    let mut silence_reported = false;
    'run: while !bridge::signal::termination_requested() {
        match cfg.wait {
            WaitMode::Spin => std::hint::spin_loop(),
            WaitMode::Hybrid => {
                if let Some(next) = timing.next_expected() {
                    pacer.idle_towards(next, clock::now_ns());
                }
            }
            WaitMode::Block => end.wait_for_sample(Duration::from_millis(100))?,
        }
        let mut newest: Option<(SensorSample, u64)> = None;
        while let Some(s) = end.receive_sample()? {
            let rx = clock::now_ns();
            if s.flags & sensor_flags::END_OF_RUN != 0 {
                // The marker's seq is the number of samples of the run: count the tail as lost.
                match books.last_seq {
                    Some(last) if s.seq > last + 1 => books.lost += s.seq - last - 1,
                    None => books.before_join += s.seq,
                    _ => {}
                }
                books.last_seq = None;
                books.end_markers += 1;
                timing = Timing::default();
                if let Some((old, old_rx)) = newest.take() {
                    answer(&end, &mut controller, &mut books, &old, old_rx)?;
                }
                if cfg.on_plant_end == OnPlantEnd::Exit {
                    break 'run;
                }
                continue;
            }
            if s.flags & sensor_flags::HANDSHAKE != 0 {
                // The plant waits for us before its clock starts: say we are here.
                let hello = Command { flags: command_flags::HANDSHAKE, ..Command::default() };
                end.send(&hello)?;
                books.handshaken = true;
                continue;
            }
            books.received += 1;
            books.sequence(s.seq);
            if newest.is_none() && timing.fresh(&s, rx) {
                answer(&end, &mut controller, &mut books, &s, rx)?;
                timing.observe(&s, rx);
                last_arrival = rx;
                silence_reported = false;
                continue;
            }
            if newest.replace((s, rx)).is_some() {
                books.skipped += 1;
            }
        }
        if newest.is_none() && books.last_seq.is_some() {
            // Silence in the middle of a run: is the plant still there? (No sample is due, so
            // this I/O delays nothing.)
            let now = clock::now_ns();
            if now - last_arrival > cfg.plant_timeout_ns && !silence_reported {
                silence_reported = true;
                let state = bridge::service::peer_state(&cfg.namespace, "plant")?;
                let seq = books.last_seq.unwrap_or(0);
                match state {
                    PeerState::Alive => println!("controller: plant silent after sample {seq}"),
                    PeerState::Dead | PeerState::Absent => {
                        let how = if state == PeerState::Dead { "died" } else { "is gone" };
                        println!("controller: the plant {how} after sample {seq} (no end of run)");
                        books.plant_losses += 1;
                        books.last_seq = None;
                        timing = Timing::default();
                        if cfg.on_plant_end == OnPlantEnd::Exit {
                            break 'run;
                        }
                        println!("controller: waiting for a plant in namespace {}", cfg.namespace);
                    }
                }
            }
        }
        if let Some((s, rx)) = newest {
            last_arrival = rx;
            silence_reported = false;
            answer(&end, &mut controller, &mut books, &s, rx)?;
            timing.observe(&s, rx);
        }
    }
    if let Some(dir) = &cfg.out_dir {
        bridge::latency::write_hgrm_files(
            dir,
            &[("controller_compute.hgrm", &books.compute), ("controller_sensor_leg.hgrm", &books.sensor_leg)],
        )?;
    }
    Ok(ControllerSummary {
        namespace: cfg.namespace.to_string(),
        pid: std::process::id(),
        mode: controller.mode().name().to_string(),
        wait: cfg.wait.to_string(),
        samples_received: books.received,
        samples_lost: books.lost,
        samples_before_join: books.before_join,
        samples_skipped: books.skipped,
        commands_sent: books.sent,
        inputs_rejected: controller.inputs_rejected(),
        outputs_limited: books.limited,
        plant_runs: books.plant_runs,
        end_markers: books.end_markers,
        plant_losses: books.plant_losses,
        latency_ns: ControllerLatency {
            compute: books.compute.percentiles(),
            sensor_leg: books.sensor_leg.percentiles(),
        },
        notes,
    })
}

#[inline]
fn answer(
    end: &ControllerEnd,
    controller: &mut Controller,
    books: &mut Books,
    sample: &SensorSample,
    rx: u64,
) -> Result<(), BridgeError> {
    let mut command = controller.step(sample);
    if command.flags & command_flags::OUTPUT_LIMITED != 0 {
        books.limited += 1;
    }
    command.seq = books.sent;
    command.receive_time_ns = rx;
    command.send_time_ns = clock::now_ns();
    end.send(&command)?;
    books.sent += 1;
    books.compute.record(command.send_time_ns - rx);
    books.sensor_leg.record(rx.saturating_sub(sample.send_time_ns));
    Ok(())
}
