//! The run's recording (`plant run --record F.mcap`): every sample sent, every command received
//! and the loop's events, at the loop's full rate, in MCAP ([`bridge_runtime::recording`] names its
//! channels and schemas).
//!
//! On two cores the loop's two processes keep both busy, so any thread of ours that runs takes
//! its time from the loop. The loop therefore writes the MCAP stream itself ([`Tap`]): each
//! record is a copy into a preallocated block of the [`spool`] (no compression, no allocation,
//! lock or I/O on the tick; where no block is free, in real time, the entry is counted lost;
//! in lock-step it is waited for). A thread of the plant ([`writer`]) wakes a few times a
//! second to write the shipped blocks to the file, and turns the loop's rare events into their
//! JSON messages, which the loop writes. The loop ships its block when it is full or
//! [`FLUSH_EVERY`] old, so a recording cut by `kill -9` is readable up to there.

mod spool;
mod writer;

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::Duration;

use bridge::sample::{Command, SensorSample};
use bridge::summary::RecordingSummary;
use bridge_runtime::recording::{Topic, command_cdr, sensor_cdr};
use mcap::write::NoSeek;

use spool::{Spool, SpoolWriter};
use writer::{Encoded, ToWriter, Totals};

/// The MCAP stream the loop writes.
type Stream = mcap::Writer<NoSeek<SpoolWriter>>;

/// Events the queues between the loop and the writer hold, each way, beyond
/// [`events_bound`]'s ticks.
pub const EVENTS: usize = 256;
/// How often the loop ships the block it fills even if it is not full (the most a `kill -9`
/// loses, with the writer's [`writer::WAKE_EVERY`]).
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

/// The loop's end of the recording: it writes the MCAP stream itself, into the spool's
/// preallocated blocks (a copy of each record; no allocation, lock or I/O).
pub(super) struct Tap {
    mcap: Stream,
    spool: Rc<RefCell<Spool>>,
    /// The channels' ids, in [`Topic::ALL`]'s order, and each one's next sequence number.
    channels: [u16; 3],
    sequence: [u32; 3],
    to_writer: SyncSender<ToWriter>,
    from_writer: Receiver<Encoded>,
    /// Lock-step: a full spool is waited for (the loop keeps no time, so nothing need be
    /// lost); in real time it is never waited for, and what it cannot take is counted lost.
    wait_when_full: bool,
    /// The tick period, s (an event's simulated time is its tick's start).
    dt: f64,
    /// When the current block is shipped even if not full, CLOCK_MONOTONIC ns.
    flush_due_ns: u64,
    /// Entries the full spool could not take.
    pub lost: u64,
    /// [`RecorderConfig::window_ticks`].
    window_ticks: Option<u64>,
    /// Whether samples and commands are not recorded now (a paused window).
    paused: bool,
    /// Samples and commands not recorded in paused windows.
    pub paused_entries: u64,
    /// What was written.
    counts: RecordingSummary,
}

/// An MCAP message record's bytes beyond its data: opcode, length, channel, sequence, times.
const MESSAGE_OVERHEAD: usize = 1 + 8 + 2 + 4 + 8 + 8;

impl Tap {
    /// Writes one message on channel `i` if the spool has room (in lock-step: waits for it).
    #[inline]
    fn put(&mut self, i: usize, time: u64, bytes: &[u8]) -> bool {
        let room = self.wait_when_full || self.spool.borrow_mut().room_for(MESSAGE_OVERHEAD + bytes.len());
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[i],
            sequence: self.sequence[i],
            log_time: time,
            publish_time: time,
        };
        let written = room && self.mcap.write_to_known_channel(&header, bytes).is_ok();
        self.sequence[i] = self.sequence[i].wrapping_add(u32::from(written));
        self.lost += u64::from(!written);
        written
    }

    /// A sample sent.
    #[inline]
    pub fn sample(&mut self, s: &SensorSample) {
        if self.paused {
            self.paused_entries += 1;
        } else if self.put(0, s.tick_time_ns, &sensor_cdr(s)) {
            self.counts.samples += 1;
        }
    }

    /// At the end of every tick (its sample sent or withheld), at `now_ns`: the events the
    /// writer encoded since the last are written, and the block is shipped if it is old.
    #[inline]
    pub fn tick_done(&mut self, now_ns: u64) {
        while let Ok(e) = self.from_writer.try_recv() {
            self.encoded(&e);
        }
        if now_ns >= self.flush_due_ns {
            self.flush_due_ns = now_ns + FLUSH_EVERY.as_nanos() as u64;
            let _ = self.spool.borrow_mut().flush();
        }
    }

    fn encoded(&mut self, e: &Encoded) {
        if self.put(2, e.at_ns, e.message()) {
            self.counts.events += 1;
        }
    }

    /// A command received at `at_ns`.
    #[inline]
    pub fn command(&mut self, c: &Command, at_ns: u64) {
        if self.paused {
            self.paused_entries += 1;
        } else if self.put(1, at_ns, &command_cdr(c)) {
            self.counts.commands += 1;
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

    /// An event at tick `tick`, now: handed to the writer to encode (plain data).
    #[inline]
    pub fn event(&mut self, e: Event, tick: u64) {
        let e = ToWriter::Event(e, tick, tick as f64 * self.dt, bridge::clock::now_ns());
        let taken =
            if self.wait_when_full { self.to_writer.send(e).is_ok() } else { self.to_writer.try_send(e).is_ok() };
        self.lost += u64::from(!taken);
    }

    /// After the loop: the writer's last events written, `summary_json` attached, the file's
    /// summary and footer written and the last block shipped.
    fn close(mut self, summary_json: String) -> Result<RecordingSummary, String> {
        self.to_writer.send(ToWriter::Drain).map_err(|_| writer_gone())?;
        loop {
            let e = self.from_writer.recv_timeout(Duration::from_secs(30)).map_err(|_| writer_gone())?;
            if e.len == 0 {
                break;
            }
            self.wait_when_full = true;
            self.encoded(&e);
        }
        let now = bridge::clock::now_ns();
        let a = mcap::Attachment {
            log_time: now,
            create_time: now,
            name: "plant.json".into(),
            media_type: "application/json".into(),
            data: std::borrow::Cow::Owned(summary_json.into_bytes()),
        };
        self.mcap.attach(&a).map_err(|e| e.to_string())?;
        self.mcap.finish().map_err(|e| e.to_string())?;
        let Tap { mcap, spool, counts, .. } = self;
        drop(mcap);
        let spool = Rc::try_unwrap(spool).map_err(|_| "the recording's spool is still shared".to_string())?;
        spool.into_inner().close().map_err(|e| e.to_string())?;
        Ok(counts)
    }
}

/// How many events each queue holds at tick period `dt`: one a tick for two of the writer's
/// wakes (a late command is an event, and a stalled controller's commands all come late), and
/// [`EVENTS`] more. The queues are allocated before the loop.
pub fn events_bound(dt: f64) -> usize {
    let ticks = 2.0 * writer::WAKE_EVERY.as_secs_f64() / dt;
    EVENTS + if ticks.is_finite() { ticks.ceil().clamp(0.0, 1e6) as usize } else { 0 }
}

fn writer_gone() -> String {
    "the recorder's writer thread is gone".into()
}

/// The recording's writer side: its thread.
pub(super) struct Recorder {
    writer: JoinHandle<Totals>,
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
    /// Creates the file, starts the writer, and writes the file's head (its schemas,
    /// channels, metadata and attachments), for the services of namespace `ns`; the loop gets
    /// the [`Tap`] (which waits for a full spool when `lockstep`).
    pub fn start(cfg: &RecorderConfig, ns: &str, dt: f64, lockstep: bool) -> Result<(Tap, Self), RecorderError> {
        let fail = |message: String| RecorderError { path: cfg.path.display().to_string(), message };
        let file = create(&cfg.path).map_err(|e| fail(e.to_string()))?;
        let (spool, drain) = spool::pool();
        let (to_writer, from_loop) = sync_channel(events_bound(dt));
        let (to_loop, from_writer) = sync_channel(events_bound(dt));
        let queues = writer::Queues { drain, from_loop, to_loop };
        let loop_cpu = cfg.loop_cpu;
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
                writer::run(file, &queues, changes.as_ref().map(|c| (c, dt)))
            })
            .map_err(|e| fail(e.to_string()))?;
        let spool = Rc::new(RefCell::new(spool));
        let (mcap, channels) = head(cfg, ns, &spool).map_err(|e| fail(e.to_string()))?;
        let _ = spool.borrow_mut().flush();
        let tap = Tap {
            mcap,
            spool,
            channels,
            sequence: [0; 3],
            to_writer,
            from_writer,
            wait_when_full: lockstep,
            dt,
            flush_due_ns: 0,
            lost: 0,
            window_ticks: cfg.window_ticks,
            paused: false,
            paused_entries: 0,
            counts: RecordingSummary::default(),
        };
        Ok((tap, Self { writer, path: cfg.path.clone() }))
    }

    /// Ends the recording: the tap's stream finished with `summary_json` attached, the writer
    /// joined once it wrote every block.
    pub fn finish(self, tap: Tap, summary_json: String) -> RecordingSummary {
        let (lost, paused) = (tap.lost, tap.paused_entries);
        let closed = tap.close(summary_json);
        let totals = self.writer.join().unwrap_or_else(|_| writer::Totals {
            error: Some("the writer thread panicked".into()),
            ..Default::default()
        });
        let mut summary = match closed {
            Ok(counts) => RecordingSummary { error: totals.error, writer_cpu_s: totals.cpu_s, ..counts },
            Err(e) => RecordingSummary { error: Some(e), ..RecordingSummary::default() },
        };
        (summary.path, summary.lost, summary.paused) = (self.path.display().to_string(), lost + totals.lost, paused);
        summary
    }
}

fn create(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::File::create(path)
}

/// The MCAP stream over the spool, its head written: records as they come, no chunks and no
/// compression (the loop writes it; a chunk's compression would be the loop's too), no
/// data-section CRC (optional in MCAP), its summary at the end.
fn head(
    cfg: &RecorderConfig,
    ns: &str,
    spool: &Rc<RefCell<Spool>>,
) -> Result<(Stream, [u16; 3]), Box<dyn std::error::Error>> {
    let options = mcap::WriteOptions::new()
        .compression(None)
        .use_chunks(false)
        .disable_seeking(true)
        .calculate_data_section_crc(false)
        .profile("")
        .library(concat!("resonant-eha-plant ", env!("CARGO_PKG_VERSION")));
    let mut mcap = options.create(NoSeek::new(SpoolWriter(spool.clone())))?;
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
    Ok((mcap, channels))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A controller that stalled sends its commands late, together: each is an event, and a
    /// burst of a writer's wake of them, at the fastest rate, is recorded whole.
    #[test]
    fn a_burst_of_late_commands_is_recorded_whole() {
        let path = std::env::temp_dir().join(format!("plant-recorder-burst-{}.mcap", std::process::id()));
        let cfg = RecorderConfig {
            path: path.clone(),
            metadata: BTreeMap::new(),
            attachments: Vec::new(),
            window_ticks: None,
            loop_cpu: None,
        };
        let dt = 1e-5;
        let (mut tap, recorder) =
            Recorder::start(&cfg, "recorder-burst-test", dt, false).unwrap_or_else(|e| panic!("{e}"));
        let burst = (writer::WAKE_EVERY.as_secs_f64() / dt).round() as u64;
        for seq in 0..burst {
            tap.event(Event::CommandLate(seq), seq);
        }
        let summary = recorder.finish(tap, "{}".into());
        let _ = std::fs::remove_file(&path);
        assert_eq!((summary.events, summary.lost, summary.error), (burst, 0, None));
    }
}
