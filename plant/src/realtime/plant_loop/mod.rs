//! The plant's loop as a type: [`PlantLoop::handshake`], then [`PlantLoop::tick`] until the run
//! is over, then [`PlantLoop::drain`] and [`PlantLoop::finish`] ([`end`]). A tick reads like the README:
//! apply the answer to sample k-1, step the model, release sample k.

use std::sync::atomic::Ordering;

use bridge::PlantEnd;
use bridge::clock;
use bridge::pacing::Pacer;
use bridge::sample::{ChannelDigest, SensorSample, sensor_flags};
use bridge_runtime::parameter_services::ParamServer;
use bridge_runtime::tuning::Tuning;

use super::accounts::{Accounts, RING};
use super::changes::ChangeLog;
use super::force_meter::{ForceMeter, Tally, TickReading};
use super::handshake::wait_for_controller;
use super::hold::DriveHold;
use super::intake::{Books, CommandIntake, Schedule};
use super::knobs::{Knobs, PlantParams};
use super::recorder::{Event, Recorder};
use super::tick_log::TickLog;
use super::watchdog::Watchdog;
use super::{RunConfig, RunError};
use crate::faults::{Faults, Missing};
use crate::{Excitation, Output, Params, Plant};

mod end;

/// How the answer due at a tick went.
struct Applied {
    demand_nm: f64,
    flags: u32,
    round_trip_ns: u32,
}

/// The plant's loop, between its handshake and its end.
pub(super) struct PlantLoop<'a> {
    cfg: &'a RunConfig,
    params: &'a Params,
    plant: Plant,
    intake: CommandIntake<'a>,
    meter: ForceMeter,
    changes: ChangeLog,
    tick_log: TickLog,
    digest: ChannelDigest,
    hold: DriveHold,
    /// The first tick of the outage the loop is in.
    outage_start: Option<u64>,
    watchdog: Watchdog,
    /// The injected faults, when a scenario was given.
    faults: Option<Faults>,
    /// Whether the last sample was withheld from the controller (an injected input stall).
    withheld_last: bool,
    /// The simulated time the command path was last passed at.
    command_t: f64,
    /// The fault windows open at the last tick ([`Faults::windows_open`]).
    fault_windows: u32,
    dt: f64,
    /// The next tick.
    k: u64,
    loop_start_ns: u64,
    /// When the last tick was done (before the drain's wait for a late answer).
    loop_end_ns: Option<u64>,
    /// What carried the loop, as found at the handshake.
    transport: &'static str,
    /// The recording's writer (`--record`); the loop's tap is the intake's.
    recording: Option<Recorder>,
    /// Whether the last tick held the safe torque (for the recording's events).
    was_safe: bool,
    /// The dead controllers the watchdog had found at the last tick (for the same).
    deaths_seen: u64,
    /// Live tuning: the parameter service and the changes applied.
    tuning: Tuning,
    /// The parameters it changes.
    knobs: Knobs,
}

impl<'a> PlantLoop<'a> {
    /// Waits until a controller has answered a handshake sample (so both directions are connected
    /// and it misses no sample of the run), then prepares the run: `None` if a signal came first.
    pub fn handshake(
        end: &'a PlantEnd,
        params: &'a Params,
        mut excitation: Excitation,
        cfg: &'a RunConfig,
    ) -> Result<Option<Self>, RunError> {
        let transport = bridge_runtime::registry::loop_transport(&cfg.namespace);
        let period = (1e9 / cfg.rate_hz).round() as u64;
        let dt = period as f64 * 1e-9;
        let (meter, changes) = (measures(cfg, &excitation), ChangeLog::new(&excitation));
        let mut knobs = Knobs::new(cfg.parameters.clone(), &mut excitation, dt);
        let (mut plant, mut hold) =
            (Plant::new(params, excitation), DriveHold::new(dt, cfg.safe_torque, cfg.safe_after_misses));
        // Served and looked at while the plant waits, so that a change asked for a tick of the
        // run is taken before it starts.
        let mut tuning = Tuning::new(ParamServer::plant(end, &cfg.namespace)?);
        let mut look = || {
            let knobs = PlantParams { knobs: &mut knobs, plant: &mut plant, hold: &mut hold };
            tuning.look(&knobs, 0);
        };
        if !wait_for_controller(end, cfg, &mut look)? {
            return Ok(None);
        }
        let watchdog = Watchdog::spawn(cfg.namespace.clone(), period, cfg.lockstep);
        let tick_log = TickLog::new(cfg.ticks.filter(|_| cfg.tick_log));
        let (tap, recording) = match &cfg.record {
            Some(r) => {
                let (tap, recording) = Recorder::start(r, &cfg.namespace.to_string(), dt, cfg.lockstep)?;
                (Some(tap), Some(recording))
            }
            None => (None, None),
        };
        let schedule = Schedule { t0: clock::now_ns() + 1_000_000, period };
        Ok(Some(Self {
            cfg,
            params,
            meter,
            changes,
            plant,
            intake: CommandIntake {
                end,
                pacer: Pacer { mode: cfg.wait, margin_ns: cfg.spin_margin_ns },
                books: Books {
                    accounts: Accounts::new(),
                    schedule,
                    limit_nm: cfg.command_limit_nm,
                    pending: None,
                    refused: false,
                    unrecorded: None,
                },
                tap,
            },
            tick_log,
            digest: ChannelDigest::default(),
            hold,
            outage_start: None,
            watchdog,
            faults: cfg.faults.clone(),
            withheld_last: false,
            command_t: 0.0,
            fault_windows: 0,
            dt,
            k: 0,
            loop_start_ns: clock::now_ns(),
            loop_end_ns: None,
            transport,
            recording,
            was_safe: false,
            deaths_seen: 0,
            tuning,
            knobs,
        }))
    }

    /// Whether another tick is to run.
    pub fn running(&self) -> bool {
        self.cfg.ticks.is_none_or(|n| self.k < n) && !bridge::signal::termination_requested()
    }

    /// Tick k at its scheduled time t_k: 1. apply the answer to sample k-1 (due at t_k), 2. step
    /// the model (ahead of t_k when the answer came early), 3. release sample k at t_k.
    #[inline]
    pub fn tick(&mut self) -> Result<(), RunError> {
        let t_k = if self.cfg.lockstep { 0 } else { self.schedule_tick() };
        let wake = self.await_answer(t_k)?;
        let mut knobs = PlantParams { knobs: &mut self.knobs, plant: &mut self.plant, hold: &mut self.hold };
        self.tuning.apply_due(&mut knobs, self.k);
        let applied = self.apply_answer();
        for change in self.changes.tick(self.k, self.plant.time_s()) {
            self.note(Event::TimelineChange(change));
        }
        // In lock-step the step is on the critical path of every step: it is timed on one in
        // STEP_TIMED_EVERY (its two clock reads are most of what timing costs).
        let timed = !self.cfg.lockstep || self.k.is_multiple_of(STEP_TIMED_EVERY);
        let step_start = if timed { clock::now_ns() } else { 0 };
        let out = self.plant.step(applied.demand_nm, self.dt);
        let accounts = &mut self.intake.books.accounts;
        if timed {
            accounts.histograms.step.record(clock::now_ns() - step_start);
        }
        if out.flags & (sensor_flags::PEAK_LIMIT | sensor_flags::CONTINUOUS_LIMIT) != 0 {
            accounts.saturated_ticks += 1;
        }
        accounts.peak_torque_nm = accounts.peak_torque_nm.max(out.applied_torque_nm.abs());
        let outside = out.flags & sensor_flags::OUT_OF_ENVELOPE != 0;
        accounts.envelope_ticks += u64::from(outside);
        self.release(t_k, wake, &out, applied.flags | out.flags, applied.round_trip_ns)?;
        // Off the answer's path: the sample is out, the next answer not due yet.
        self.tuning.answer_applied();
        let (next, now) = (self.k, clock::now_ns());
        let knobs = PlantParams { knobs: &mut self.knobs, plant: &mut self.plant, hold: &mut self.hold };
        self.tuning.look_if_due(&knobs, next, now);
        if outside && self.cfg.stop_outside_envelope {
            return Err(RunError::OutsideEnvelope { tick: self.k - 1, sim_time_s: out.sim_time_s });
        }
        Ok(())
    }

    /// t_k, after a stall (the process woke far past it) moved on to the next period boundary:
    /// the skipped slots are counted, and the sample flagged `STALLED`.
    #[inline]
    fn schedule_tick(&mut self) -> u64 {
        if let Some(skipped) = self.intake.books.schedule.skip_stall(self.k, clock::now_ns()) {
            let accounts = &mut self.intake.books.accounts;
            accounts.stalls += 1;
            accounts.stalled_ticks += skipped;
            if accounts.stall_log.len() < accounts.stall_log.capacity() {
                accounts.stall_log.push([self.k, skipped]);
            }
            accounts.carry_flags |= sensor_flags::STALLED;
            self.note(Event::Stall(skipped));
        }
        self.intake.books.schedule.tick(self.k)
    }

    /// Waits for the answer to sample k-1: until t_k, or in lock-step until it comes (a silent
    /// controller fails the run). Returns when the wait ended.
    #[inline]
    fn await_answer(&mut self, t_k: u64) -> Result<u64, RunError> {
        // A sample withheld by an injected stall is answered by nobody: its tick is a miss.
        let (k, awaited) = (self.k, self.k.checked_sub(1).filter(|_| !self.withheld_last));
        if !self.cfg.lockstep {
            return Ok(self.intake.wait(awaited, t_k, k, true)?);
        }
        let timeout = self.cfg.lockstep_timeout_ns;
        let t = self.intake.wait_lockstep(awaited, clock::now_ns() + timeout, k)?;
        if !self.intake.books.answered(awaited) {
            if bridge::signal::termination_requested() {
                return Err(RunError::Interrupted);
            }
            return Err(RunError::LockstepSilence { seq: k - 1, seconds: timeout as f64 * 1e-9 });
        }
        Ok(t)
    }

    /// Applies the answer to sample k-1, or counts its miss; holds the safe torque while the
    /// controller is absent or silent.
    #[inline]
    fn apply_answer(&mut self) -> Applied {
        let k = self.k;
        let due = k > 0;
        self.intake.books.refused = false;
        let mut applied = Applied { demand_nm: 0.0, flags: 0, round_trip_ns: 0 };
        let mut dropped = None;
        let (hold, accounts, watch) = (&mut self.hold, &mut self.intake.books.accounts, &self.watchdog.flags);
        if due {
            let arriving = self.intake.books.pending.take();
            match arriving {
                Some(_) => {
                    accounts.on_time += 1;
                    applied.round_trip_ns = u32::try_from(accounts.last_on_time_round_trip_ns).unwrap_or(u32::MAX);
                    hold.answered();
                    if let Some(start) = self.outage_start.take() {
                        accounts.close_outage(start, k);
                        watch.in_outage.store(false, Ordering::Relaxed);
                    }
                }
                None => {
                    accounts.misses += 1;
                    applied.flags |= sensor_flags::COMMAND_MISSING;
                    if hold.missed() {
                        accounts.outages += 1;
                        let start = k + 1 - hold.misses_in_row();
                        self.outage_start = Some(start);
                        watch.outage_started_tick.store(start, Ordering::Relaxed);
                        watch.in_outage.store(true, Ordering::Relaxed);
                    }
                }
            }
            // What reaches the drive: the command that came, or what the injected path lets out.
            let (delivered, missing) = match &mut self.faults {
                Some(f) => {
                    self.command_t = self.plant.time_s();
                    let delays = &mut accounts.histograms.injected_delay;
                    let path = f.command_path();
                    (path.map_or(arriving, |p| p.pass(k, arriving, self.command_t, delays)), f.missing())
                }
                None => (arriving, Missing::Hold),
            };
            hold.deliver(delivered.map(|c| c.torque_demand_nm), missing);
            dropped = self.faults.as_mut().and_then(Faults::take_dropped);
        }
        let missed = applied.flags & sensor_flags::COMMAND_MISSING != 0;
        self.tick_log.set(k, due, (!missed).then_some(applied.round_trip_ns));
        let (demand_nm, safe) = hold.demand(due);
        if safe {
            applied.flags |= sensor_flags::SAFE_STATE;
            accounts.safe_ticks += 1;
        }
        applied.demand_nm = demand_nm;
        if let Some(seq) = dropped {
            self.note(Event::CommandDropped(seq));
        }
        if safe != self.was_safe {
            self.was_safe = safe;
            self.note(if safe { Event::SafeStateEntered } else { Event::SafeStateLeft });
        }
        if self.intake.tap.is_some() {
            let deaths = self.watchdog.flags.deaths.load(Ordering::Relaxed);
            if deaths > self.deaths_seen {
                self.deaths_seen = deaths;
                self.note(Event::ControllerGone);
            }
        }
        applied
    }

    /// A fault window's opening or closing, for the recording.
    #[inline]
    fn note_fault_windows(&mut self, open: u32) {
        let mut changed = open ^ self.fault_windows;
        self.fault_windows = open;
        while changed != 0 {
            let bit = changed.trailing_zeros();
            changed &= changed - 1;
            self.note(if open & (1 << bit) != 0 { Event::FaultStarted(bit) } else { Event::FaultEnded(bit) });
        }
    }

    /// An event of tick k, for the recording.
    #[inline]
    fn note(&mut self, e: Event) {
        if let Some(tap) = &mut self.intake.tap {
            tap.event(e, self.k);
        }
    }

    /// Releases sample k at t_k (in lock-step: now), stamped with that time, and records it.
    #[inline]
    fn release(
        &mut self,
        t_k: u64,
        mut wake: u64,
        out: &Output,
        flags: u32,
        round_trip_ns: u32,
    ) -> Result<(), RunError> {
        let k = self.k;
        // The readings are ready before t_k; only the stamps and the flags wait for it.
        let (channels, withheld, windows) = match &mut self.faults {
            Some(f) => (
                f.sensors(&out.channels, out.sim_time_s),
                f.withhold(out.sim_time_s),
                f.windows_open(self.command_t, out.sim_time_s),
            ),
            None => (out.channels, false, 0),
        };
        if withheld != self.withheld_last {
            self.note(if withheld { Event::InputStallStarted } else { Event::InputStallEnded });
        }
        self.note_fault_windows(windows);
        self.withheld_last = withheld;
        if !self.cfg.lockstep && wake < t_k {
            wake = self.intake.wait(None, t_k, k, false)?;
        }
        let accounts = &mut self.intake.books.accounts;
        let send_time = clock::now_ns();
        let tick_time = if self.cfg.lockstep { send_time } else { t_k };
        let flags = flags | std::mem::take(&mut accounts.carry_flags);
        let sample = SensorSample {
            seq: k,
            tick_time_ns: tick_time,
            send_time_ns: send_time,
            sim_time_s: out.sim_time_s,
            channels,
            applied_torque_nm: out.applied_torque_nm,
            flags,
            round_trip_ns,
        };
        if let Some(tap) = &mut self.intake.tap {
            if k == 0 {
                tap.event(Event::RunStarted, 0);
            }
            tap.window(k);
        }
        if !withheld {
            if self.intake.end.publish(&sample)? == 0 {
                accounts.undelivered += 1;
            }
            self.digest.add(&sample);
            if let Some(tap) = &mut self.intake.tap {
                tap.sample(&sample);
            }
        }
        self.after_release(out, (tick_time, send_time, wake));
        Ok(())
    }

    /// After sample k's release (`stamps`: its tick and send times, and when the loop woke for
    /// it): the recording's tick, the books, the force meter, and the tick counted. Off the
    /// answer's path: nothing is received before the next poll.
    #[inline]
    fn after_release(&mut self, out: &Output, (tick_time, send_time, wake): (u64, u64, u64)) {
        let k = self.k;
        if let Some(tap) = &mut self.intake.tap {
            tap.tick_done(send_time);
        }
        // The answer's latencies, off its path: the sample it fed is out.
        self.intake.books.record_latencies();
        let accounts = &mut self.intake.books.accounts;
        // What the answer will need.
        accounts.tick_times[(k as usize) % RING] = tick_time;
        accounts.send_times[(k as usize) % RING] = send_time;
        accounts.histograms.wake_lateness.record(wake.saturating_sub(tick_time));
        let t = out.sim_time_s;
        self.meter.push(&TickReading {
            t,
            dt: self.dt,
            x: out.channels.test_machine_position_m,
            freq_hz: self.plant.excitation().frequency_hz(t),
            amplitude_m: self.plant.excitation().amplitude_at_m(t),
            force: out.channels.load_cell_force_n,
            torque: out.applied_torque_nm,
            tally: Tally {
                safe: accounts.safe_ticks,
                missed: accounts.misses,
                rejected: accounts.rejected,
                envelope: accounts.envelope_ticks,
            },
        });
        self.k += 1;
        self.watchdog.flags.tick.store(self.k, Ordering::Relaxed);
    }
}

/// Lock-step times the plant's step on one tick in this many.
pub const STEP_TIMED_EVERY: u64 = 16;

/// The period log, preallocated for the whole run. Bounded: a longer run's later periods are
/// counted (`periods_dropped`), not logged. Sized for the run at its highest frequency, and at
/// least for an endless run's count or every period the run's ticks can hold (a period is more
/// than two ticks), whichever is fewer: room for a frequency raised live.
fn measures(cfg: &RunConfig, excitation: &Excitation) -> ForceMeter {
    let capacity = match cfg.ticks {
        Some(n) => {
            let at_highest = (n as f64 / cfg.rate_hz * excitation.max_frequency_hz() * 1.2) as usize + 16;
            let room = usize::try_from(n / 2 + 16).unwrap_or(usize::MAX).min(super::ENDLESS_PERIOD_LOG);
            at_highest.max(room).min(super::MAX_PERIOD_LOG)
        }
        None => super::ENDLESS_PERIOD_LOG,
    };
    ForceMeter::new(cfg.settle_s, excitation.frequency_hz(0.0), capacity)
}
