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
//! Between ticks the plant polls the command subscriber and stamps each arrival; a command that
//! arrives after its deadline is counted late and never applied out of order. In lock-step the
//! plant instead waits for each answer and goes on at once, as fast as the two processes allow.
//! The loop allocates nothing of its own, takes no lock and does no I/O: a watchdog thread
//! reports outages and dead controllers from atomics, and files are written after the loop.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use bridge::clock;
use bridge::latency::LatencyHistogram;
use bridge::pacing::{Pacer, WaitMode};
use bridge::sample::{ChannelDigest, Command, SensorSample, command_flags, sensor_flags};
use bridge::service::PeerState;
use bridge::summary::{ForceSummary, PlantLatency, PlantSummary};
use bridge::{BridgeError, Namespace, PlantEnd};

use crate::measure::{self, Harmonic};
use crate::{Excitation, Params, Plant};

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
    /// Lock-step: how long to wait for one answer before giving up, ns.
    pub lockstep_timeout_ns: u64,
    /// Folder for the `.hgrm` histogram files (written after the loop).
    pub out_dir: Option<PathBuf>,
    /// Also write [`TICK_LOG`] into `out_dir`: one word per tick (needs `ticks`).
    pub tick_log: bool,
}

/// The per-tick log in the run folder: one little-endian u32 per tick k, the round trip in ns of
/// the answer applied at tick k (to sample k-1; [`TICK_NONE`] when none was due, [`TICK_MISS`]
/// for a deadline miss). Written after the loop from a buffer filled before it.
pub const TICK_LOG: &str = "ticks.u32";
/// With the tick log: the round trips of the answers applied on time, one histogram per second
/// of the run (HdrHistogram's interval log).
pub const ROUND_TRIP_HLOG: &str = "plant_round_trip.hlog";
/// In the tick log: no answer was due (tick 0).
pub const TICK_NONE: u32 = 0;
/// In the tick log: the answer missed its deadline.
pub const TICK_MISS: u32 = u32::MAX;

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The transport failed.
    #[error(transparent)]
    Bridge(#[from] BridgeError),
    /// A result file could not be written.
    #[error(transparent)]
    File(#[from] bridge::latency::FileError),
    /// No controller came.
    #[error("no controller connected in namespace {namespace} within {seconds} s")]
    NoController {
        /// The namespace.
        namespace: String,
        /// The time waited.
        seconds: f64,
    },
    /// In lock-step the controller stopped answering.
    #[error("lock-step: no answer to sample {seq} within {seconds} s (controller gone?)")]
    LockstepSilence {
        /// The sample unanswered.
        seq: u64,
        /// The time waited.
        seconds: f64,
    },
}

/// Per-sample times kept for the answers, by sequence number modulo this.
const RING: usize = 4096;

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
    outages: u64,
    broken_ticks: u64,
    longest_outage_ticks: u64,
    last_command_seq: Option<u64>,
    /// The highest `answers_seq` of a sample sent (even if the command was refused): the drain
    /// waits for the last sample's.
    highest_answer: Option<u64>,
    /// Flags to raise on the next sample (late or rejected commands seen since the last one).
    carry_flags: u32,
    /// Round trip of the last on-time answer, ns (carried in the sample that applies it).
    last_on_time_round_trip_ns: u64,
    tick_times: Box<[u64; RING]>,
    send_times: Box<[u64; RING]>,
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
            outages: 0,
            broken_ticks: 0,
            longest_outage_ticks: 0,
            last_command_seq: None,
            highest_answer: None,
            carry_flags: 0,
            last_on_time_round_trip_ns: 0,
            tick_times: Box::new([0; RING]),
            send_times: Box::new([0; RING]),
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

/// One period of the excitation (between upward zero crossings of x), for `periods.csv`.
#[derive(Debug, Clone, Copy)]
struct PeriodRecord {
    end_s: f64,
    freq_hz: f64,
    force_fundamental_n: f64,
    force_rms_n: f64,
    torque_mean_nm: f64,
    torque_amplitude_nm: f64,
}

/// Measures the transmitted force and the applied torque: over whole periods after settling
/// (restarted when the excitation frequency changes), and period by period. Preallocated.
struct Recorder {
    settle_s: f64,
    freq: f64,
    force: Harmonic,
    torque: Harmonic,
    start_s: Option<f64>,
    whole: Option<(Harmonic, Harmonic, f64)>,
    periods_done: u64,
    period_force: Harmonic,
    period_torque: Harmonic,
    last_x: f64,
    last_crossing_s: Option<f64>,
    log: Vec<PeriodRecord>,
    dropped: u64,
}

impl Recorder {
    fn new(settle_s: f64, freq: f64, capacity: usize) -> Self {
        let f = freq.max(1e-9);
        Self {
            settle_s,
            freq: f,
            force: Harmonic::new(f),
            torque: Harmonic::new(f),
            start_s: None,
            whole: None,
            periods_done: 0,
            period_force: Harmonic::new(f),
            period_torque: Harmonic::new(f),
            last_x: 0.0,
            last_crossing_s: None,
            log: Vec::with_capacity(capacity),
            dropped: 0,
        }
    }

    /// `torque` was held over the tick ending at `t`, of length `dt`: it is placed at the tick's
    /// start, where the controller's demand for it was evaluated, so its phase is the demand's.
    #[inline]
    fn push(&mut self, t: f64, dt: f64, x: f64, freq_now: f64, force: f64, torque: f64) {
        // Period by period, between upward zero crossings of x.
        if self.last_x < 0.0 && x >= 0.0 {
            if let Some(last) = self.last_crossing_s {
                let (f, q) = (self.period_force.summary(), self.period_torque.summary());
                let record = PeriodRecord {
                    end_s: t,
                    freq_hz: 1.0 / (t - last),
                    force_fundamental_n: f.fundamental_amplitude,
                    force_rms_n: f.rms,
                    torque_mean_nm: q.mean,
                    torque_amplitude_nm: q.fundamental_amplitude,
                };
                if self.log.len() < self.log.capacity() {
                    self.log.push(record);
                } else {
                    self.dropped += 1;
                }
            }
            self.last_crossing_s = Some(t);
            self.period_force = Harmonic::new(freq_now.max(1e-9));
            self.period_torque = Harmonic::new(freq_now.max(1e-9));
        }
        self.last_x = x;
        self.period_force.push(t, force);
        self.period_torque.push(t - dt, torque);
        // Whole periods after settling, at one frequency.
        if t <= self.settle_s {
            return;
        }
        if freq_now != self.freq || self.start_s.is_none() {
            self.freq = freq_now.max(1e-9);
            self.force = Harmonic::new(self.freq);
            self.torque = Harmonic::new(self.freq);
            self.start_s = Some(t);
            self.periods_done = 0;
            self.whole = None;
        }
        self.force.push(t, force);
        self.torque.push(t - dt, torque);
        let periods = ((t - self.start_s.unwrap_or(t)) * self.freq + 1e-9).floor() as u64;
        if periods > self.periods_done {
            self.periods_done = periods;
            self.whole = Some((self.force.clone(), self.torque.clone(), periods as f64 / self.freq));
        }
    }

    fn write_csv(&self, path: &std::path::Path) -> std::io::Result<()> {
        use std::io::Write;
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(w, "end_s,freq_hz,force_fundamental_n,force_rms_n,torque_mean_nm,torque_amplitude_nm")?;
        for r in &self.log {
            writeln!(
                w,
                "{},{},{},{},{},{}",
                r.end_s, r.freq_hz, r.force_fundamental_n, r.force_rms_n, r.torque_mean_nm, r.torque_amplitude_nm
            )?;
        }
        w.flush()
    }
}

/// What the loop tells the watchdog thread, lock-free.
#[derive(Default)]
struct Status {
    tick: AtomicU64,
    in_outage: AtomicBool,
    outage_started_tick: AtomicU64,
    done: AtomicBool,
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
    /// The awaited sample was answered with a command that was refused (lock-step goes on,
    /// holding the last command, instead of waiting for an answer that will not come).
    refused: bool,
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
            if c.answers_seq < sent {
                books.highest_answer = books.highest_answer.max(Some(c.answers_seq));
            }
            let valid =
                c.torque_demand_nm.is_finite() && c.torque_demand_nm.abs() <= self.limit_nm && c.answers_seq < sent;
            if !valid {
                books.rejected += 1;
                books.carry_flags |= sensor_flags::COMMAND_REJECTED;
                self.refused |= Some(c.answers_seq) == awaited;
                continue;
            }
            let j = c.answers_seq;
            let recent = sent - j <= RING as u64;
            let tick_time = if recent { books.tick_times[(j as usize) % RING] } else { self.schedule.tick(j) };
            books.round_trip.record(now.saturating_sub(tick_time));
            // The legs need the controller's stamps on this machine's clock: a client that does
            // not stamp (zeros), or stamps on another clock, leaves them out.
            let sent_at = books.send_times[(j as usize) % RING];
            if recent && sent_at <= c.receive_time_ns && c.receive_time_ns <= c.send_time_ns && c.send_time_ns <= now {
                books.sensor_leg.record(c.receive_time_ns - sent_at);
                books.controller_compute.record(c.send_time_ns - c.receive_time_ns);
                books.command_leg.record(now - c.send_time_ns);
            }
            if Some(j) == awaited && now <= deadline && self.pending.is_none() {
                books.last_on_time_round_trip_ns = now.saturating_sub(tick_time);
                self.pending = Some(c);
            } else {
                books.late += 1;
                books.carry_flags |= sensor_flags::COMMAND_LATE;
            }
        }
        Ok(())
    }

    /// Waits in the pacer's mode until `deadline`, polling for the answer to `awaited`; with
    /// `until_answer`, returns as soon as that answer is there. Returns the time it returned.
    #[inline]
    fn wait(&mut self, awaited: Option<u64>, deadline: u64, sent: u64, until_answer: bool) -> Result<u64, BridgeError> {
        loop {
            let now = clock::now_ns();
            self.poll(awaited, deadline, sent)?;
            let answered = awaited.is_none() || self.pending.is_some() || self.refused;
            if now >= deadline || (until_answer && answered) {
                return Ok(now);
            }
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
            return Ok(summary(cfg, &plant, &books, 0, 0.0, None, ChannelDigest::default(), 0, notes));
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

    let status = Arc::new(Status::default());
    let watchdog = spawn_watchdog(cfg.namespace.clone(), Arc::clone(&status), period, cfg.lockstep);

    // The force and torque measures, preallocated for the whole run.
    let freq = excitation.frequency_hz(0.0);
    let capacity = match cfg.ticks {
        Some(n) => (n as f64 / cfg.rate_hz * excitation.max_frequency_hz() * 1.2) as usize + 16,
        None => 100_000,
    };
    let mut recorder = Recorder::new(cfg.settle_s, freq, capacity);
    // Filled with a non-zero word now (every page written, none left to fault in the loop).
    let mut tick_log: Vec<u32> = match (cfg.tick_log, cfg.ticks) {
        (true, Some(n)) => vec![TICK_MISS; usize::try_from(n).unwrap_or(0)],
        _ => Vec::new(),
    };
    let mut digest = ChannelDigest::default();

    let schedule = Schedule { t0: clock::now_ns() + 1_000_000, period };
    let mut link = Link {
        end: &end,
        books,
        pacer: Pacer { mode: cfg.wait, margin_ns: cfg.spin_margin_ns },
        schedule,
        limit_nm: cfg.command_limit_nm,
        pending: None,
        refused: false,
    };
    // The mean of the commands (for the hold-mean safe torque), over about 0.25 s.
    let mean_alpha = (dt / 0.25).min(1.0);
    let mut command_mean = 0.0;
    let mut torque = 0.0;
    let mut misses_in_row = 0u64;
    let mut outage_start: Option<u64> = None;
    let mut k = 0u64;
    let loop_start = clock::now_ns();
    let mut failure = None;
    while cfg.ticks.is_none_or(|n| k < n) && !bridge::signal::termination_requested() {
        let t_k = if cfg.lockstep { 0 } else { schedule.tick(k) };
        let awaited = k.checked_sub(1);
        // 1. The answer to sample k-1, due at t_k (lock-step: whenever it comes).
        let mut wake = if cfg.lockstep {
            let since = clock::now_ns();
            let t = link.wait(awaited, since + cfg.lockstep_timeout_ns, k, true)?;
            if awaited.is_some() && link.pending.is_none() && !link.refused {
                failure =
                    Some(RunError::LockstepSilence { seq: k - 1, seconds: cfg.lockstep_timeout_ns as f64 * 1e-9 });
                break;
            }
            t
        } else {
            link.wait(awaited, t_k, k, true)?
        };
        let safe_torque = match cfg.safe_torque {
            SafeTorque::Fixed(t) => t,
            SafeTorque::HoldMean => command_mean,
        };
        link.refused = false;
        let books = &mut link.books;
        let mut flags = 0;
        let mut applied_round_trip_ns = 0u32;
        if awaited.is_some() {
            match link.pending.take() {
                Some(c) => {
                    books.on_time += 1;
                    applied_round_trip_ns = u32::try_from(books.last_on_time_round_trip_ns).unwrap_or(u32::MAX);
                    torque = c.torque_demand_nm;
                    command_mean += mean_alpha * (torque - command_mean);
                    misses_in_row = 0;
                    if let Some(start) = outage_start.take() {
                        let ticks = k - start;
                        books.broken_ticks += ticks;
                        books.longest_outage_ticks = books.longest_outage_ticks.max(ticks);
                        status.in_outage.store(false, Ordering::Relaxed);
                    }
                }
                None => {
                    books.misses += 1;
                    misses_in_row += 1;
                    flags |= sensor_flags::COMMAND_MISSING;
                    if misses_in_row == cfg.safe_after_misses {
                        books.outages += 1;
                        let start = k + 1 - misses_in_row;
                        outage_start = Some(start);
                        status.outage_started_tick.store(start, Ordering::Relaxed);
                        status.in_outage.store(true, Ordering::Relaxed);
                    }
                }
            }
        }
        if let Some(slot) = tick_log.get_mut(k as usize) {
            *slot = if awaited.is_none() {
                TICK_NONE
            } else if flags & sensor_flags::COMMAND_MISSING != 0 {
                TICK_MISS
            } else {
                applied_round_trip_ns.min(TICK_MISS - 1)
            };
        }
        let demand = if misses_in_row >= cfg.safe_after_misses || awaited.is_none() {
            flags |= sensor_flags::SAFE_STATE;
            books.safe_ticks += 1;
            safe_torque
        } else {
            torque
        };
        // 2. Advance the model, ahead of t_k when the answer came early.
        let step_start = clock::now_ns();
        let out = plant.step(demand, dt);
        books.step.record(clock::now_ns() - step_start);
        flags |= out.flags;
        if out.flags & (sensor_flags::PEAK_LIMIT | sensor_flags::CONTINUOUS_LIMIT) != 0 {
            books.saturated_ticks += 1;
        }
        // 3. Release sample k at t_k.
        if !cfg.lockstep && wake < t_k {
            wake = link.wait(None, t_k, k, false)?;
        }
        let books = &mut link.books;
        let tick_time = if cfg.lockstep { clock::now_ns() } else { t_k };
        books.wake_lateness.record(wake.saturating_sub(tick_time));
        flags |= std::mem::take(&mut books.carry_flags);
        let send_time = clock::now_ns();
        books.tick_times[(k as usize) % RING] = tick_time;
        books.send_times[(k as usize) % RING] = send_time;
        let sample = SensorSample {
            seq: k,
            tick_time_ns: tick_time,
            send_time_ns: send_time,
            sim_time_s: out.sim_time_s,
            channels: out.channels,
            applied_torque_nm: out.applied_torque_nm,
            flags,
            round_trip_ns: applied_round_trip_ns,
        };
        if end.publish(&sample)? == 0 {
            books.undelivered += 1;
        }
        digest.add(&sample);
        let t = out.sim_time_s;
        recorder.push(
            t,
            dt,
            out.channels.test_machine_position_m,
            excitation.frequency_hz(t),
            out.channels.load_cell_force_n,
            out.applied_torque_nm,
        );
        k += 1;
        status.tick.store(k, Ordering::Relaxed);
    }
    let loop_end = clock::now_ns();

    // The answer to the last sample is due at t_k too; then late answers get a grace period.
    if k > 0 && failure.is_none() {
        let deadline = if cfg.lockstep { clock::now_ns() + cfg.lockstep_timeout_ns } else { schedule.tick(k) };
        link.wait(Some(k - 1), deadline, k, true)?;
        if link.pending.take().is_some() {
            link.books.on_time += 1;
        } else {
            link.books.misses += 1;
            // Wait for the controller's answer to the last sample (it will be late), so that
            // every command it sends is received and accounted.
            let grace = clock::now_ns() + cfg.drain_ns;
            while clock::now_ns() < grace && link.books.highest_answer < Some(k - 1) && end.controller_present() {
                link.poll(None, 0, k)?;
                std::hint::spin_loop();
            }
        }
    }
    if let Some(start) = outage_start {
        link.books.broken_ticks += k - start;
        link.books.longest_outage_ticks = link.books.longest_outage_ticks.max(k - start);
    }
    if k > 0 {
        let marker = SensorSample {
            seq: k,
            tick_time_ns: clock::now_ns(),
            send_time_ns: clock::now_ns(),
            sim_time_s: plant.time_s(),
            flags: sensor_flags::END_OF_RUN,
            ..SensorSample::default()
        };
        end.publish(&marker)?;
    }
    status.done.store(true, Ordering::Relaxed);
    let controller_deaths = watchdog.join().unwrap_or(0);
    if let Some(e) = failure {
        return Err(e);
    }

    let books = link.books;
    let duration_s = loop_end.saturating_sub(loop_start) as f64 * 1e-9;
    let amplitude_m = excitation.amplitude_m();
    let force = match &recorder.whole {
        Some((f, q, measured_s)) if amplitude_m > 0.0 => {
            let (s, q) = (f.summary(), q.summary());
            let k_spring = params.flex_plate.stiffness_n_per_m;
            Some(ForceSummary {
                freq_hz: recorder.freq,
                amplitude_mm: amplitude_m * 1e3,
                measured_s: *measured_s,
                apparent_stiffness_rms_kn_per_mm: measure::apparent_stiffness_rms_kn_per_mm(&s, amplitude_m),
                apparent_stiffness_fundamental_kn_per_mm: measure::apparent_stiffness_fundamental_kn_per_mm(
                    &s,
                    amplitude_m,
                ),
                spring_stiffness_kn_per_mm: k_spring * 1e-6,
                net_force_rms_n: s.rms,
                net_force_fundamental_n: s.fundamental_amplitude,
                fundamental_phase_deg: s.fundamental_phase_rad.to_degrees(),
                rms_reduction: k_spring * amplitude_m / std::f64::consts::SQRT_2 / s.rms,
                fundamental_reduction: k_spring * amplitude_m / s.fundamental_amplitude,
                torque_mean_nm: q.mean,
                torque_amplitude_nm: q.fundamental_amplitude,
                torque_phase_deg: q.fundamental_phase_rad.to_degrees(),
            })
        }
        _ => None,
    };
    if let Some(dir) = &cfg.out_dir {
        bridge::latency::write_hgrm_files(
            dir,
            &[
                ("plant_round_trip.hgrm", &books.round_trip),
                ("plant_wake_lateness.hgrm", &books.wake_lateness),
                ("plant_step.hgrm", &books.step),
                ("plant_sensor_leg.hgrm", &books.sensor_leg),
                ("plant_command_leg.hgrm", &books.command_leg),
                ("plant_controller_compute.hgrm", &books.controller_compute),
            ],
        )?;
        let path = dir.join("periods.csv");
        recorder
            .write_csv(&path)
            .map_err(|source| bridge::latency::FileError { path: path.display().to_string(), source })?;
        if cfg.tick_log {
            let logged = &tick_log[..(k as usize).min(tick_log.len())];
            let path = dir.join(TICK_LOG);
            let bytes: Vec<u8> = logged.iter().flat_map(|w| w.to_le_bytes()).collect();
            std::fs::write(&path, bytes)
                .map_err(|source| bridge::latency::FileError { path: path.display().to_string(), source })?;
            write_round_trip_hlog(&dir.join(ROUND_TRIP_HLOG), logged, period)?;
        }
    }
    let mut summary = summary(cfg, &plant, &books, k, duration_s, force, digest, controller_deaths, notes);
    if !cfg.lockstep {
        summary.first_tick_ns = Some(schedule.t0);
        summary.period_ns = Some(period);
    }
    summary.periods_recorded = recorder.log.len() as u64;
    summary.periods_dropped = recorder.dropped;
    Ok(summary)
}

/// The tick log's on-time round trips as an interval log, a histogram per second.
fn write_round_trip_hlog(
    path: &std::path::Path,
    ticks: &[u32],
    period_ns: u64,
) -> Result<(), bridge::latency::FileError> {
    let per_interval = (1_000_000_000 / period_ns.max(1)).max(1) as usize;
    let intervals: Vec<_> = ticks
        .chunks(per_interval)
        .enumerate()
        .map(|(i, chunk)| {
            let mut h = LatencyHistogram::new();
            chunk.iter().filter(|&&t| t != TICK_NONE && t != TICK_MISS).for_each(|&t| h.record(u64::from(t)));
            let start = std::time::Duration::from_nanos((i * per_interval) as u64 * period_ns);
            (start, std::time::Duration::from_nanos(chunk.len() as u64 * period_ns), h)
        })
        .collect();
    bridge::latency::write_hlog(
        path,
        "round trip of the commands applied on time, ns, a histogram per second (misses are in ticks.u32)",
        &intervals,
    )
}

/// Reports outages and dead controllers while the loop runs, from the loop's atomics and the
/// node registry: printing and listing nodes are I/O, kept off the loop's thread. Returns the
/// number of dead controller processes it found.
fn spawn_watchdog(ns: Namespace, status: Arc<Status>, period_ns: u64, lockstep: bool) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let mut deaths = 0;
        let mut reported_outage = false;
        let mut reported_gone = false;
        let mut last_check = std::time::Instant::now();
        while !status.done.load(Ordering::Relaxed) {
            std::thread::sleep(std::time::Duration::from_millis(20));
            let in_outage = status.in_outage.load(Ordering::Relaxed);
            let tick = status.tick.load(Ordering::Relaxed);
            let at = |t: u64| {
                if lockstep {
                    format!("tick {t}")
                } else {
                    format!("tick {t} ({:.3} s)", t as f64 * period_ns as f64 * 1e-9)
                }
            };
            if in_outage && !reported_outage {
                let start = status.outage_started_tick.load(Ordering::Relaxed);
                println!("plant: controller silent since {}: holding the safe torque", at(start));
                reported_outage = true;
            } else if !in_outage && reported_outage {
                println!("plant: controller answering again at {}", at(tick));
                reported_outage = false;
            }
            // While the controller is silent, ask the node registry (every 200 ms) whether its
            // process is gone: dead (registered, process gone) or already cleaned away by a node
            // created since (iceoryx2 removes dead nodes then).
            if in_outage && !reported_gone && last_check.elapsed() >= std::time::Duration::from_millis(200) {
                last_check = std::time::Instant::now();
                match bridge::service::peer_state(&ns, "controller") {
                    Ok(PeerState::Dead) => {
                        deaths += 1;
                        reported_gone = true;
                        match bridge::service::remove_dead_nodes(&ns) {
                            Ok(removed) => {
                                for n in removed {
                                    println!("plant: {} (pid {}) is dead; its resources are removed", n.name, n.pid);
                                }
                            }
                            Err(e) => println!("plant: the controller is dead; its resources stay: {e}"),
                        }
                    }
                    Ok(PeerState::Absent) => {
                        deaths += 1;
                        reported_gone = true;
                        println!("plant: the controller is gone (no controller node registered)");
                    }
                    Ok(PeerState::Alive) | Err(_) => {}
                }
            }
            if !in_outage {
                reported_gone = false;
            }
        }
        deaths
    })
}

#[allow(clippy::too_many_arguments)]
fn summary(
    cfg: &RunConfig,
    plant: &Plant,
    books: &Books,
    cycles: u64,
    duration_s: f64,
    force: Option<ForceSummary>,
    digest: ChannelDigest,
    controller_deaths: u64,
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
        outages: books.outages,
        broken_s: books.broken_ticks as f64 * tick_s,
        longest_outage_s: books.longest_outage_ticks as f64 * tick_s,
        controller_deaths,
        lockstep_steps_per_s: (cfg.lockstep && duration_s > 0.0).then(|| cycles as f64 / duration_s),
        channels_digest: format!("{:016x}", digest.0),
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
        periods_recorded: 0,
        periods_dropped: 0,
        first_tick_ns: None,
        period_ns: None,
        notes,
    }
}
