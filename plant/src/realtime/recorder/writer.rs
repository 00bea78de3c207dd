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
}

/// The thread: until the loop's side closes the block queue and every block is written.
pub(super) fn run(mut file: std::fs::File, q: &Queues, changes: Option<(&ParamChanges, f64)>) -> Totals {
    let mut t = Totals::default();
    loop {
        let more = q.drain.write_shipped(&mut file, &mut t.error);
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
