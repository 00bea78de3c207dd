//! The recorder's thread, off the loop: it writes the blocks the loop ships, and turns the
//! loop's events (plain data) and the owners' parameter announcements into their JSON
//! messages, which it hands back to the loop to put in the file (one writer of the MCAP
//! stream: the loop's tap). It wakes every [`WAKE_EVERY`], never at the loop's call.

use std::sync::mpsc::{Receiver, SyncSender, TryRecvError};
use std::time::Duration;

use bridge_runtime::parameter_services::ParamChanges;
use bridge_runtime::recording::{EventKind, LoopEvent};

use super::Event;
use super::spool::Drain;

/// How often the thread wakes.
pub const WAKE_EVERY: Duration = Duration::from_millis(20);
/// Disk blocks reserved ahead of the thread's writes, bytes: a write into reserved blocks costs
/// the thread (and so, on a machine whose cores the loop keeps busy, the loop) less CPU than
/// one the file system allocates for, page by page (MEASUREMENTS, #40).
pub const RESERVE_AHEAD: u64 = 32 << 20;
/// The longest event message, bytes.
pub const EVENT_BYTES: usize = 1024;

/// What the loop tells the thread.
#[derive(Debug, Clone, Copy)]
pub(super) enum ToWriter {
    /// An event at a tick, its simulated time and when it happened (CLOCK_MONOTONIC ns).
    Event(Event, u64, f64, u64),
    /// The loop is over: hand back what is left, then [`Encoded::END`].
    Drain,
}

/// An event's JSON message, for the loop to write: when it happened and its bytes.
#[derive(Debug, Clone, Copy)]
pub(super) struct Encoded {
    pub at_ns: u64,
    pub len: usize,
    pub bytes: [u8; EVENT_BYTES],
}

impl Encoded {
    /// After [`ToWriter::Drain`]: nothing more comes.
    pub const END: Encoded = Encoded { at_ns: 0, len: 0, bytes: [0; EVENT_BYTES] };

    fn of(event: &LoopEvent, at_ns: u64) -> Option<Self> {
        let json = serde_json::to_vec(event).ok()?;
        let mut e = Encoded { at_ns, len: json.len(), bytes: [0; EVENT_BYTES] };
        e.bytes.get_mut(..json.len())?.copy_from_slice(&json);
        Some(e)
    }

    /// The message's bytes.
    pub fn message(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

/// The thread's queues.
pub(super) struct Queues {
    pub drain: Drain,
    pub from_loop: Receiver<ToWriter>,
    pub to_loop: SyncSender<Encoded>,
}

/// What the thread counted.
#[derive(Debug, Default)]
pub(super) struct Totals {
    /// Events it could not hand back (the loop's queue full, or a message too long).
    pub lost: u64,
    /// Why the file is not complete.
    pub error: Option<String>,
    /// The thread's CPU time, s.
    pub cpu_s: Option<f64>,
}

/// The recording's file, its blocks reserved [`RESERVE_AHEAD`] of its writes.
struct Reserving {
    file: std::fs::File,
    written: u64,
    /// Up to where blocks are reserved; `None` once the file refused a reservation.
    reserved: Option<u64>,
}

impl std::io::Write for Reserving {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        let end = self.written + bytes.len() as u64;
        if self.reserved.is_some_and(|r| end > r) {
            let ahead = RESERVE_AHEAD.max(bytes.len() as u64);
            let reserved = bridge_runtime::files::reserve(&self.file, self.written, ahead);
            self.reserved = reserved.ok().map(|()| self.written + ahead);
        }
        let n = self.file.write(bytes)?;
        self.written += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

impl Reserving {
    /// Releases the blocks reserved past the file's end.
    fn release(&self) {
        if self.reserved.is_some_and(|r| r > 0)
            && let Err(e) = self.file.set_len(self.written)
        {
            println!("recorder: the disk blocks reserved past the recording's end are kept: {e}");
        }
    }
}

/// The thread: until the loop's side closes the block queue and every block is written.
pub(super) fn run(file: std::fs::File, q: &Queues, changes: Option<(&ParamChanges, f64)>) -> Totals {
    let mut t = Totals::default();
    let mut out = Reserving { file, written: 0, reserved: Some(0) };
    loop {
        let more = q.drain.write_shipped(&mut out, &mut t.error);
        loop {
            match q.from_loop.try_recv() {
                Ok(ToWriter::Event(e, tick, sim_time_s, at)) => {
                    hand_back(q, &mut t, &LoopEvent { tick, sim_time_s, kind: kind(e) }, at);
                }
                Ok(ToWriter::Drain) => {
                    let _ = q.to_loop.send(Encoded::END);
                }
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => break,
            }
        }
        if let Some((c, dt)) = changes {
            while let Ok(Some(r)) = c.receive() {
                hand_back(q, &mut t, &changed(&r, dt), bridge::clock::now_ns());
            }
        }
        if !more {
            out.release();
            t.cpu_s = bridge_runtime::rt::thread_cpu_s();
            return t;
        }
        std::thread::sleep(WAKE_EVERY);
    }
}

fn hand_back(q: &Queues, t: &mut Totals, event: &LoopEvent, at_ns: u64) {
    let taken = Encoded::of(event, at_ns).is_some_and(|e| q.to_loop.try_send(e).is_ok());
    t.lost += u64::from(!taken);
}

/// A live parameter change, as an event at the tick it took effect (stamped when it was heard).
fn changed(r: &bridge::params::ParamReply, dt: f64) -> LoopEvent {
    let name = bridge::params::text(&r.name).unwrap_or("?").to_string();
    let (value, previous, owner) = (r.value, r.previous_said(), r.owner().map(str::to_string));
    let kind = EventKind::ParameterChanged { name, value, previous, owner };
    LoopEvent { tick: r.tick, sim_time_s: r.tick as f64 * dt, kind }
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;
    use std::os::unix::fs::MetadataExt;

    /// Blocks are reserved ahead of the writes, the file's length is what was written, and the
    /// blocks past it are released at the end.
    #[test]
    fn blocks_are_reserved_ahead_and_released_at_the_end() {
        let path = std::env::temp_dir().join(format!("plant-recorder-reserve-{}.bin", std::process::id()));
        let file = std::fs::File::create(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut out = Reserving { file, written: 0, reserved: Some(0) };
        let block = vec![7u8; 100 << 10];
        out.write_all(&block).unwrap_or_else(|e| panic!("{e}"));
        let disk = |out: &Reserving| out.file.metadata().map(|m| (m.len(), m.blocks() * 512)).unwrap_or_default();
        let (len, held) = disk(&out);
        // A file system that cannot reserve is written all the same.
        let reserved = out.reserved.is_some();
        assert_eq!(len, block.len() as u64);
        assert!(!reserved || held >= RESERVE_AHEAD, "{held} bytes of blocks held");
        out.release();
        let (len, held) = disk(&out);
        let _ = std::fs::remove_file(&path);
        assert_eq!(len, block.len() as u64);
        assert!(held < RESERVE_AHEAD / 2, "{held} bytes of blocks still held");
    }
}
