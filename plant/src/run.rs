//! `plant run`: the rig as a real-time process behind the bridge. It owns the clock.
//!
//! Each tick k, at its scheduled time t_k = t_0 + k·T:
//! 1. the command answering sample k-1 must have arrived (it was due at t_k); it is applied
//!    (zero-order hold over the tick, a one-sample delay like a digital drive). If it has not
//!    arrived, that is a deadline miss: counted, flagged in sample k, the last command held;
//!    after `safe_after_misses` misses in a row the plant holds its safe torque instead;
//! 2. the model advances one period;
//! 3. sample k is published stamped with t_k (its *scheduled* time, so lateness shows up in the
//!    round trip instead of being hidden).
//!
//! Between ticks the plant polls the command subscriber, stamping each arrival; a command that
//! arrives after its deadline is counted late and never applied out of order. Everything in the
//! loop is preallocated: no allocation, no locking, no I/O until the run ends.

use std::path::PathBuf;

use bridge::clock;
use bridge::latency::LatencyHistogram;
use bridge::pacing::{Pacer, WaitMode};
use bridge::sample::{Command, SensorSample, command_flags, sensor_flags};
use bridge::summary::{ForceSummary, PlantLatency, PlantSummary};
use bridge::{BridgeError, Namespace, PlantEnd};

use crate::measure::{self, Harmonic};
use crate::{Excitation, Params, Plant};

/// How the plant runs.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Services' namespace.
    pub namespace: Namespace,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Ticks to run (`None`: until SIGINT/SIGTERM).
    pub ticks: Option<u64>,
    /// Wait mode between ticks.
    pub wait: WaitMode,
    /// `hybrid`'s spin margin, ns.
    pub spin_margin_ns: u64,
    /// Torque held when no controller answers, N·m.
    pub safe_torque_nm: f64,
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
    /// Folder for the `.hgrm` histogram files (written after the loop).
    pub out_dir: Option<PathBuf>,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The transport failed.
    #[error(transparent)]
    Bridge(#[from] BridgeError),
    /// A histogram file could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// No controller came.
    #[error("no controller connected in namespace {namespace} within {seconds} s")]
    NoController {
        /// The namespace.
        namespace: String,
        /// The time waited.
        seconds: f64,
    },
}

/// Sample send times by sequence number, for the sensor leg of late answers.
const SEND_TIME_RING: usize = 4096;

/// The loop's accounting, all preallocated.
struct Books {
    commands_received: u64,
    on_time: u64,
    misses: u64,
    late: u64,
    rejected: u64,
    lost: u64,
    undelivered: u64,
    safe_ticks: u64,
    saturated_ticks: u64,
    last_command_seq: Option<u64>,
    /// Flags to raise on the next sample (late or rejected commands seen since the last one).
    carry_flags: u32,
    send_times: Box<[u64; SEND_TIME_RING]>,
    round_trip: LatencyHistogram,
    wake_lateness: LatencyHistogram,
    step: LatencyHistogram,
    sensor_leg: LatencyHistogram,
    command_leg: LatencyHistogram,
    controller_compute: LatencyHistogram,
}

impl Books {
    fn new() -> Self {
        Self {
            commands_received: 0,
            on_time: 0,
            misses: 0,
            late: 0,
            rejected: 0,
            lost: 0,
            undelivered: 0,
            safe_ticks: 0,
            saturated_ticks: 0,
            last_command_seq: None,
            carry_flags: 0,
            send_times: Box::new([0; SEND_TIME_RING]),
            round_trip: LatencyHistogram::new(),
            wake_lateness: LatencyHistogram::new(),
            step: LatencyHistogram::new(),
            sensor_leg: LatencyHistogram::new(),
            command_leg: LatencyHistogram::new(),
            controller_compute: LatencyHistogram::new(),
        }
    }
}

/// The schedule: t_k = t0 + k·period.
#[derive(Clone, Copy)]
struct Schedule {
    t0: u64,
    period: u64,
}

impl Schedule {
    #[inline]
    fn tick(&self, k: u64) -> u64 {
        self.t0 + k * self.period
    }
}

/// The loop's transport side: the bridge end, the books and the command awaited.
struct Link<'a> {
    end: &'a PlantEnd,
    books: Books,
    pacer: Pacer,
    schedule: Schedule,
    limit_nm: f64,
    /// The on-time answer to the awaited sample, once it has come.
    pending: Option<Command>,
}

impl Link<'_> {
    /// Takes every waiting command. `awaited` is the sample whose answer is due at `deadline`;
    /// `sent` how many samples exist.
    #[inline]
    fn poll(&mut self, awaited: Option<u64>, deadline: u64, sent: u64) -> Result<(), BridgeError> {
        let books = &mut self.books;
        while let Some(c) = self.end.receive_command()? {
            let now = clock::now_ns();
            if c.flags & command_flags::HANDSHAKE != 0 {
                continue; // a spare answer to a handshake sample: not a command
            }
            books.commands_received += 1;
            match books.last_command_seq {
                Some(last) if c.seq > last + 1 => books.lost += c.seq - last - 1,
                None if c.seq > 0 => books.lost += c.seq,
                _ => {} // in order, or a restarted controller counting from 0 again
            }
            books.last_command_seq = Some(c.seq);
            let valid =
                c.torque_demand_nm.is_finite() && c.torque_demand_nm.abs() <= self.limit_nm && c.answers_seq < sent;
            if !valid {
                books.rejected += 1;
                books.carry_flags |= sensor_flags::COMMAND_REJECTED;
                continue;
            }
            let j = c.answers_seq;
            books.round_trip.record(now.saturating_sub(self.schedule.tick(j)));
            // The legs need the controller's stamps on this machine's clock: a client that does
            // not stamp (zeros), or stamps on another clock, leaves them out.
            let sent_at = books.send_times[(j as usize) % SEND_TIME_RING];
            if sent - j <= SEND_TIME_RING as u64
                && sent_at <= c.receive_time_ns
                && c.receive_time_ns <= c.send_time_ns
                && c.send_time_ns <= now
            {
                books.sensor_leg.record(c.receive_time_ns - sent_at);
                books.controller_compute.record(c.send_time_ns - c.receive_time_ns);
                books.command_leg.record(now - c.send_time_ns);
            }
            if Some(j) == awaited && now <= deadline && self.pending.is_none() {
                self.pending = Some(c);
            } else {
                books.late += 1;
                books.carry_flags |= sensor_flags::COMMAND_LATE;
            }
        }
        Ok(())
    }

    /// Waits in the pacer's mode until `deadline`, polling for the answer to `awaited`; returns
    /// the wake-up time.
    #[inline]
    fn wait_until(&mut self, awaited: Option<u64>, deadline: u64, sent: u64) -> Result<u64, BridgeError> {
        loop {
            let now = clock::now_ns();
            self.poll(awaited, deadline, sent)?;
            if now >= deadline {
                return Ok(now);
            }
            let answered = awaited.is_none() || self.pending.is_some();
            match self.pacer.mode {
                WaitMode::Spin => std::hint::spin_loop(),
                WaitMode::Hybrid | WaitMode::Block if answered => self.pacer.idle_towards(deadline, now),
                WaitMode::Hybrid => std::hint::spin_loop(),
                WaitMode::Block => self.end.wait_for_command(std::time::Duration::from_nanos(deadline - now))?,
            }
        }
    }
}

/// Runs the plant behind the bridge until its ticks are done or a signal stops it.
pub fn run(
    params: &Params,
    excitation: Excitation,
    cfg: &RunConfig,
    notes: Vec<String>,
) -> Result<PlantSummary, RunError> {
    let end = PlantEnd::open(&cfg.namespace, cfg.wait == WaitMode::Block)?;
    let period = (1e9 / cfg.rate_hz).round() as u64;
    let dt = period as f64 * 1e-9;
    let mut plant = Plant::new(params, excitation.clone());
    let books = Books::new();

    // Handshake: the clock starts once a controller has answered a handshake sample, so both
    // directions are connected and the controller misses no sample of the run.
    let waiting_since = clock::now_ns();
    let mut told = false;
    let hello = SensorSample { flags: sensor_flags::HANDSHAKE, ..SensorSample::default() };
    'handshake: loop {
        if bridge::signal::termination_requested() {
            return Ok(summary(cfg, &plant, &books, 0, 0.0, None, notes));
        }
        if let Some(limit) = cfg.start_timeout_s
            && (clock::now_ns() - waiting_since) as f64 * 1e-9 > limit
        {
            return Err(RunError::NoController { namespace: cfg.namespace.to_string(), seconds: limit });
        }
        if !told && !end.controller_present() {
            println!("plant: waiting for a controller in namespace {}", cfg.namespace);
            told = true;
        }
        end.publish(&SensorSample { send_time_ns: clock::now_ns(), ..hello })?;
        let until = clock::now_ns() + 1_000_000;
        while clock::now_ns() < until {
            while let Some(c) = end.receive_command()? {
                if c.flags & command_flags::HANDSHAKE != 0 {
                    break 'handshake;
                }
            }
            clock::sleep_until_ns(clock::now_ns() + 50_000);
        }
    }

    // Force measurement over whole periods after settling: a snapshot at each period boundary.
    let freq = excitation.frequency_hz(0.0);
    let mut force = Harmonic::new(freq.max(1e-9));
    let mut force_at_boundary: Option<(Harmonic, f64)> = None;
    let mut periods_seen = 0u64;

    let schedule = Schedule { t0: clock::now_ns() + 1_000_000, period };
    let mut link = Link {
        end: &end,
        books,
        pacer: Pacer { mode: cfg.wait, margin_ns: cfg.spin_margin_ns },
        schedule,
        limit_nm: cfg.command_limit_nm,
        pending: None,
    };
    let mut torque = cfg.safe_torque_nm;
    let mut misses_in_row = 0u64;
    let mut k = 0u64;
    let loop_start = schedule.t0;
    while cfg.ticks.is_none_or(|n| k < n) && !bridge::signal::termination_requested() {
        let t_k = schedule.tick(k);
        let awaited = k.checked_sub(1);
        let wake = link.wait_until(awaited, t_k, k)?;
        let books = &mut link.books;
        books.wake_lateness.record(wake - t_k);
        let mut flags = std::mem::take(&mut books.carry_flags);
        if awaited.is_some() {
            match link.pending.take() {
                Some(c) => {
                    books.on_time += 1;
                    torque = c.torque_demand_nm;
                    misses_in_row = 0;
                }
                None => {
                    books.misses += 1;
                    misses_in_row += 1;
                    flags |= sensor_flags::COMMAND_MISSING;
                }
            }
        }
        let applied_demand = if misses_in_row >= cfg.safe_after_misses || awaited.is_none() {
            flags |= sensor_flags::SAFE_STATE;
            books.safe_ticks += 1;
            cfg.safe_torque_nm
        } else {
            torque
        };
        let step_start = clock::now_ns();
        let out = plant.step(applied_demand, dt);
        books.step.record(clock::now_ns() - step_start);
        flags |= out.flags;
        if out.flags & (sensor_flags::PEAK_LIMIT | sensor_flags::CONTINUOUS_LIMIT) != 0 {
            books.saturated_ticks += 1;
        }
        let send_time = clock::now_ns();
        books.send_times[(k as usize) % SEND_TIME_RING] = send_time;
        let sample = SensorSample {
            seq: k,
            tick_time_ns: t_k,
            send_time_ns: send_time,
            sim_time_s: out.sim_time_s,
            channels: out.channels,
            applied_torque_nm: out.applied_torque_nm,
            flags,
            reserved: 0,
        };
        if end.publish(&sample)? == 0 {
            books.undelivered += 1;
        }
        if out.sim_time_s > cfg.settle_s {
            force.push(out.sim_time_s, out.channels.load_cell_force_n);
            let periods = ((out.sim_time_s - cfg.settle_s) * freq).floor() as u64;
            if periods > periods_seen {
                periods_seen = periods;
                force_at_boundary = Some((force.clone(), periods as f64 / freq));
            }
        }
        k += 1;
    }
    let loop_end = clock::now_ns();

    // The answer to the last sample is due at t_k too; then late answers get a grace period.
    if k > 0 {
        let t_k = schedule.tick(k);
        link.wait_until(Some(k - 1), t_k, k)?;
        if link.pending.take().is_some() {
            link.books.on_time += 1;
        } else {
            link.books.misses += 1;
            let grace = clock::now_ns() + cfg.drain_ns;
            let late_before = link.books.late;
            while clock::now_ns() < grace && link.books.late == late_before && end.controller_present() {
                link.poll(None, 0, k)?;
                std::hint::spin_loop();
            }
        }
        let marker = SensorSample {
            seq: k,
            tick_time_ns: t_k,
            send_time_ns: clock::now_ns(),
            sim_time_s: plant.time_s(),
            flags: sensor_flags::END_OF_RUN,
            ..SensorSample::default()
        };
        end.publish(&marker)?;
    }

    let books = link.books;
    let duration_s = loop_end.saturating_sub(loop_start) as f64 * 1e-9;
    let force = match (&excitation, force_at_boundary) {
        (Excitation::Sine { amplitude_m, .. }, Some((h, measured_s))) => {
            let s = h.summary();
            let k_spring = params.flex_plate.stiffness_n_per_m;
            Some(ForceSummary {
                freq_hz: freq,
                amplitude_mm: amplitude_m * 1e3,
                measured_s,
                apparent_stiffness_rms_kn_per_mm: measure::apparent_stiffness_rms_kn_per_mm(&s, *amplitude_m),
                apparent_stiffness_fundamental_kn_per_mm: measure::apparent_stiffness_fundamental_kn_per_mm(
                    &s,
                    *amplitude_m,
                ),
                spring_stiffness_kn_per_mm: k_spring * 1e-6,
                net_force_rms_n: s.rms,
                rms_reduction: k_spring * amplitude_m / std::f64::consts::SQRT_2 / s.rms,
                fundamental_reduction: k_spring * amplitude_m / s.fundamental_amplitude,
            })
        }
        _ => None,
    };
    if let Some(dir) = &cfg.out_dir {
        for (name, h) in [
            ("plant_round_trip.hgrm", &books.round_trip),
            ("plant_wake_lateness.hgrm", &books.wake_lateness),
            ("plant_step.hgrm", &books.step),
            ("plant_sensor_leg.hgrm", &books.sensor_leg),
            ("plant_command_leg.hgrm", &books.command_leg),
            ("plant_controller_compute.hgrm", &books.controller_compute),
        ] {
            let path = dir.join(name);
            h.write_hgrm(&path).map_err(|source| RunError::Io { path: path.display().to_string(), source })?;
        }
    }
    Ok(summary(cfg, &plant, &books, k, duration_s, force, notes))
}

fn summary(
    cfg: &RunConfig,
    plant: &Plant,
    books: &Books,
    cycles: u64,
    duration_s: f64,
    force: Option<ForceSummary>,
    notes: Vec<String>,
) -> PlantSummary {
    PlantSummary {
        namespace: cfg.namespace.to_string(),
        pid: std::process::id(),
        rate_hz: cfg.rate_hz,
        lockstep: false,
        wait: cfg.wait.to_string(),
        duration_s,
        sim_time_s: plant.time_s(),
        cycles,
        samples_sent: cycles,
        samples_undelivered: books.undelivered,
        commands_received: books.commands_received,
        on_time_commands: books.on_time,
        deadline_misses: books.misses,
        late_commands: books.late,
        rejected_commands: books.rejected,
        lost_commands: books.lost,
        safe_state_ticks: books.safe_ticks,
        saturated_ticks: books.saturated_ticks,
        latency_ns: PlantLatency {
            round_trip: books.round_trip.percentiles(),
            wake_lateness: books.wake_lateness.percentiles(),
            step: books.step.percentiles(),
            sensor_leg: books.sensor_leg.percentiles(),
            command_leg: books.command_leg.percentiles(),
            controller_compute: books.controller_compute.percentiles(),
        },
        force,
        notes,
    }
}
