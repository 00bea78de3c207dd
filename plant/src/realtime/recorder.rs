//! The run's recording (`plant run --record F.mcap`): every sample sent, every command received
//! and the loop's events, at the loop's full rate, in MCAP ([`bridge_runtime::recording`] names its
//! channels and schemas). The loop hands each entry to a preallocated bounded queue
//! ([`Tap::push`]: a copy, no allocation, lock or I/O in real time, where a full queue counts
//! the entry lost; in lock-step a full queue is waited for); a thread of its own writes the
//! file, closing a chunk every [`FLUSH_EVERY`] so that the file is readable up to there if the
//! process is killed.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use bridge::sample::{Command, SensorSample};
use bridge::summary::RecordingSummary;
use bridge_runtime::recording::{EventKind, LoopEvent, Topic, command_cdr, sensor_cdr};

/// Entries the queue holds: at 100 kHz, 0.2 s of samples and commands.
pub const QUEUE: usize = 1 << 16;
/// How often the writer closes a chunk (the most a `kill -9` loses).
pub const FLUSH_EVERY: Duration = Duration::from_millis(500);
/// The largest file attached (a spec, a parameter file, a fault file), bytes.
pub const MAX_ATTACHMENT_BYTES: u64 = 1 << 20;

/// What to record and what to attach.
#[derive(Debug, Clone)]
pub struct RecorderConfig {
    /// The MCAP file.
    pub path: PathBuf,
    /// Metadata of the run (`run`: rate, namespace, lock-step...).
    pub metadata: BTreeMap<String, String>,
    /// What is attached: the run's arguments, parameters, timeline, faults, spec (name, media
    /// type, bytes).
    pub attachments: Vec<(String, String, Vec<u8>)>,
    /// `--record-windows-s` in ticks: the samples and commands of every other window of this
    /// many ticks are not recorded, the first window's first.
    pub window_ticks: Option<u64>,
    /// The CPU the loop is pinned to: the writer keeps off it ([`bridge_runtime::rt::helper_thread`]).
    pub loop_cpu: Option<usize>,
}

/// An event as the loop hands it over: plain data, no allocation.
#[derive(Debug, Clone, Copy)]
pub(super) enum Event {
    RunStarted,
    SafeStateEntered,
    SafeStateLeft,
    Stall(u64),
    InputStallStarted,
    InputStallEnded,
    ControllerGone,
    TimelineChange(u64),
    CommandRejected(u64),
    CommandDuplicate(u64),
    CommandLate(u64),
    CommandDropped(u64),
    RecordingPaused,
    RecordingResumed,
    FaultStarted(u32),
    FaultEnded(u32),
    RunEnded,
}

/// One entry of the queue.
#[derive(Debug, Clone, Copy)]
enum Entry {
    Sample(SensorSample),
    /// A command and when it was received (CLOCK_MONOTONIC ns).
    Command(Command, u64),
    /// An event at a tick, its simulated time and when it happened (CLOCK_MONOTONIC ns).
    Event(Event, u64, f64, u64),
}

/// The loop's end of the queue.
pub(super) struct Tap {
    tx: SyncSender<Entry>,
    /// Lock-step: a full queue is waited for (the loop keeps no time, so nothing need be lost);
    /// in real time it is never waited for, and what it cannot take is counted lost.
    wait_when_full: bool,
    /// The tick period, s (an event's simulated time is its tick's start).
    dt: f64,
    /// Entries the full queue could not take.
    pub lost: u64,
    /// [`RecorderConfig::window_ticks`].
    window_ticks: Option<u64>,
    /// Whether samples and commands are not recorded now (a paused window).
    paused: bool,
    /// Samples and commands not recorded in paused windows.
    pub paused_entries: u64,
}

impl Tap {
    #[inline]
    fn push(&mut self, e: Entry) {
        let taken = if self.wait_when_full { self.tx.send(e).is_ok() } else { self.tx.try_send(e).is_ok() };
        self.lost += u64::from(!taken);
    }

    /// A sample sent.
    #[inline]
    pub fn sample(&mut self, s: &SensorSample) {
        if self.paused {
            self.paused_entries += 1;
        } else {
            self.push(Entry::Sample(*s));
        }
    }

    /// A command received at `at_ns`.
    #[inline]
    pub fn command(&mut self, c: &Command, at_ns: u64) {
        if self.paused {
            self.paused_entries += 1;
        } else {
            self.push(Entry::Command(*c, at_ns));
        }
    }

    /// At tick k, before its sample: with windows, pauses or resumes at a window's first tick
    /// and records that as an event.
    #[inline]
    pub fn window(&mut self, k: u64) {
        let Some(w) = self.window_ticks.filter(|w| k.is_multiple_of(*w)) else { return };
        let pause = (k / w).is_multiple_of(2);
        if pause != self.paused {
            self.paused = pause;
            self.event(if pause { Event::RecordingPaused } else { Event::RecordingResumed }, k);
        }
    }

    /// An event at tick `tick`, now.
    #[inline]
    pub fn event(&mut self, e: Event, tick: u64) {
        self.push(Entry::Event(e, tick, tick as f64 * self.dt, bridge::clock::now_ns()));
    }
}

/// The recording's writer side: the thread, and how to give it the run's last words.
pub(super) struct Recorder {
    /// The run's summary JSON, attached before the file is finished.
    last: SyncSender<String>,
    writer: JoinHandle<Result<RecordingSummary, String>>,
    path: PathBuf,
}

/// Why a recording could not start.
#[derive(Debug, thiserror::Error)]
#[error("recording {path}: {message}")]
pub struct RecorderError {
    path: String,
    message: String,
}

impl Recorder {
    /// Creates the file (its schemas, channels, metadata and attachments written) and starts
    /// the writer, for the services of namespace `ns`; the loop gets the [`Tap`] (which waits
    /// for a full queue when `lockstep`).
    pub fn start(cfg: &RecorderConfig, ns: &str, dt: f64, lockstep: bool) -> Result<(Tap, Self), RecorderError> {
        let fail = |message: String| RecorderError { path: cfg.path.display().to_string(), message };
        let mut file = open(cfg, ns).map_err(|e| fail(e.to_string()))?;
        let (tx, rx) = sync_channel(QUEUE);
        let (last, last_rx) = sync_channel(1);
        let (path, loop_cpu) = (cfg.path.clone(), cfg.loop_cpu);
        let namespace = bridge::Namespace::new(ns).map_err(|e| fail(e.to_string()))?;
        let writer = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || {
                for note in bridge_runtime::rt::helper_thread(loop_cpu) {
                    println!("recorder: {note}");
                }
                // The owners' announcements of live changes: the writer's own, off the loop.
                let changes = bridge_runtime::parameter_services::ParamChanges::open(&namespace, "recorder")
                    .inspect_err(|e| println!("recorder: no parameter changes recorded: {e}"))
                    .ok();
                write(&mut file, &rx, &last_rx, changes.as_ref().map(|c| (c, dt)))
            })
            .map_err(|e| fail(e.to_string()))?;
        let tap = Tap {
            tx,
            wait_when_full: lockstep,
            dt,
            lost: 0,
            window_ticks: cfg.window_ticks,
            paused: false,
            paused_entries: 0,
        };
        Ok((tap, Self { last, writer, path }))
    }

    /// Ends the recording: the loop's tap closed, the queue drained, `summary_json` attached,
    /// the file finished.
    pub fn finish(self, tap: Tap, summary_json: String) -> RecordingSummary {
        let Recorder { last, writer, path } = self;
        let _ = last.try_send(summary_json);
        let (lost, paused) = (tap.lost, tap.paused_entries);
        drop(tap);
        let mut summary = match writer.join() {
            Ok(Ok(s)) => s,
            Ok(Err(e)) => RecordingSummary { error: Some(e), ..RecordingSummary::default() },
            Err(_) => {
                RecordingSummary { error: Some("the writer thread panicked".into()), ..RecordingSummary::default() }
            }
        };
        (summary.path, summary.lost, summary.paused) = (path.display().to_string(), lost, paused);
        summary
    }
}

/// The open file and its channels' ids, in [`Topic::ALL`]'s order.
struct File {
    mcap: mcap::Writer<BufWriter<std::fs::File>>,
    channels: [u16; 3],
}

fn open(cfg: &RecorderConfig, ns: &str) -> Result<File, Box<dyn std::error::Error>> {
    if let Some(dir) = cfg.path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let out = BufWriter::new(std::fs::File::create(&cfg.path)?);
    let options = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Lz4))
        .chunk_size(Some(4 << 20))
        .profile("")
        .library(concat!("resonant-eha-plant ", env!("CARGO_PKG_VERSION")));
    let mut mcap = options.create(out)?;
    let mut channels = [0u16; 3];
    for (slot, topic) in channels.iter_mut().zip(Topic::ALL) {
        let (name, encoding, text, message_encoding) = topic.schema();
        let schema = mcap.add_schema(name, encoding, text.as_bytes())?;
        *slot = mcap.add_channel(schema, &topic.name(ns), message_encoding, &BTreeMap::new())?;
    }
    mcap.write_metadata(&mcap::records::Metadata { name: "run".into(), metadata: cfg.metadata.clone() })?;
    for (name, media_type, data) in &cfg.attachments {
        let now = bridge::clock::now_ns();
        let a = mcap::Attachment {
            log_time: now,
            create_time: now,
            name: name.clone(),
            media_type: media_type.clone(),
            data: std::borrow::Cow::Borrowed(data),
        };
        mcap.attach(&a)?;
    }
    mcap.flush()?;
    Ok(File { mcap, channels })
}

/// The writer thread: entries until the loop's end closes the queue, a chunk closed every
/// [`FLUSH_EVERY`], then the summary attached and the file finished.
fn write(
    f: &mut File,
    rx: &Receiver<Entry>,
    last: &Receiver<String>,
    changes: Option<(&bridge_runtime::parameter_services::ParamChanges, f64)>,
) -> Result<RecordingSummary, String> {
    let mut s = RecordingSummary::default();
    let mut flushed = Instant::now();
    let mut sequence = [0u32; 3];
    loop {
        if let Some((c, dt)) = changes {
            while let Ok(Some(r)) = c.receive() {
                changed(f, &r, dt, &mut s, &mut sequence).map_err(|e| e.to_string())?;
            }
        }
        match rx.try_recv() {
            Ok(e) => one(f, e, &mut s, &mut sequence).map_err(|e| e.to_string())?,
            Err(TryRecvError::Empty) => std::thread::sleep(Duration::from_millis(1)),
            Err(TryRecvError::Disconnected) => break,
        }
        if flushed.elapsed() >= FLUSH_EVERY {
            f.mcap.flush().map_err(|e| e.to_string())?;
            flushed = Instant::now();
        }
    }
    if let Ok(json) = last.try_recv() {
        let now = bridge::clock::now_ns();
        let a = mcap::Attachment {
            log_time: now,
            create_time: now,
            name: "plant.json".into(),
            media_type: "application/json".into(),
            data: std::borrow::Cow::Owned(json.into_bytes()),
        };
        f.mcap.attach(&a).map_err(|e| e.to_string())?;
    }
    f.mcap.finish().map_err(|e| e.to_string())?;
    Ok(s)
}

/// Writes one entry on its channel, stamped with its tick's time (a command with its arrival,
/// an event with when it happened).
fn one(f: &mut File, e: Entry, s: &mut RecordingSummary, sequence: &mut [u32; 3]) -> mcap::McapResult<()> {
    match e {
        Entry::Sample(x) => {
            s.samples += 1;
            put(f, 0, x.tick_time_ns, &sensor_cdr(&x), sequence)
        }
        Entry::Command(c, at) => {
            s.commands += 1;
            put(f, 1, at, &command_cdr(&c), sequence)
        }
        Entry::Event(ev, tick, sim_time_s, at) => {
            s.events += 1;
            let event = LoopEvent { tick, sim_time_s, kind: kind(ev) };
            put(f, 2, at, &serde_json::to_vec(&event).unwrap_or_default(), sequence)
        }
    }
}

/// A live parameter change, as an event at the tick it took effect (stamped when it was heard).
fn changed(
    f: &mut File,
    r: &bridge::params::ParamReply,
    dt: f64,
    s: &mut RecordingSummary,
    sequence: &mut [u32; 3],
) -> mcap::McapResult<()> {
    s.events += 1;
    let name = bridge::params::text(&r.name).unwrap_or("?").to_string();
    let (value, previous, owner) = (r.value, r.previous_said(), r.owner().map(str::to_string));
    let kind = EventKind::ParameterChanged { name, value, previous, owner };
    let event = LoopEvent { tick: r.tick, sim_time_s: r.tick as f64 * dt, kind };
    put(f, 2, bridge::clock::now_ns(), &serde_json::to_vec(&event).unwrap_or_default(), sequence)
}

fn put(f: &mut File, i: usize, time: u64, bytes: &[u8], sequence: &mut [u32; 3]) -> mcap::McapResult<()> {
    let header = mcap::records::MessageHeader {
        channel_id: f.channels[i],
        sequence: sequence[i],
        log_time: time,
        publish_time: time,
    };
    sequence[i] = sequence[i].wrapping_add(1);
    f.mcap.write_to_known_channel(&header, bytes)
}

fn kind(e: Event) -> EventKind {
    match e {
        Event::RunStarted => EventKind::RunStarted,
        Event::SafeStateEntered => EventKind::SafeStateEntered,
        Event::SafeStateLeft => EventKind::SafeStateLeft,
        Event::Stall(skipped) => EventKind::Stall { skipped },
        Event::InputStallStarted => EventKind::InputStallStarted,
        Event::InputStallEnded => EventKind::InputStallEnded,
        Event::ControllerGone => EventKind::ControllerGone,
        Event::TimelineChange(change) => EventKind::TimelineChange { change },
        Event::CommandRejected(seq) => EventKind::CommandRejected { seq },
        Event::CommandDuplicate(seq) => EventKind::CommandDuplicate { seq },
        Event::CommandLate(seq) => EventKind::CommandLate { seq },
        Event::CommandDropped(seq) => EventKind::CommandDropped { seq },
        Event::RecordingPaused => EventKind::RecordingPaused,
        Event::RecordingResumed => EventKind::RecordingResumed,
        Event::FaultStarted(bit) => EventKind::FaultStarted { fault: crate::faults::fault_name(bit) },
        Event::FaultEnded(bit) => EventKind::FaultEnded { fault: crate::faults::fault_name(bit) },
        Event::RunEnded => EventKind::RunEnded,
    }
}
