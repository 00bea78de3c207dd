//! Live tuning in an owner's loop (the controller's, the plant's): the parameter requests taken
//! between ticks (a few at a time, so that a flood of them delays no answer), each change
//! checked against its range and applied just before the tick it applies from, answered with
//! that tick and kept for the summary. Nothing here allocates once the loop runs.

use crate::parameter_services::{ParamCall, ParamServer};
use bridge::params::{self, NEXT_TICK, ParamReply, ParamSpec, ParameterChange, param_ops, param_status};

/// What an owner lets live tuning change.
pub trait Tunable {
    /// The parameters, each with its unit and range.
    fn parameters(&self) -> &[ParamSpec];

    /// A parameter's value now.
    fn parameter(&self, name: &str) -> Option<f64>;

    /// Sets a parameter, already checked against its range, from tick `tick` on (called
    /// between two ticks). False: it could not be applied (nothing changed).
    fn set_parameter(&mut self, name: &str, value: f64, tick: u64) -> bool;
}

/// How often a loop looks for parameter requests, ns (between ticks).
pub const LOOK_EVERY_NS: u64 = 50_000;
/// Most changes waiting for their tick.
const MAX_WAITING: usize = 16;
/// Most requests taken at one look.
const MAX_PER_LOOK: usize = 4;

/// A change waiting for its tick, or applied and waiting for its answer.
struct Waiting {
    call: ParamCall,
    /// The parameter, as an index into the owner's [`Tunable::parameters`].
    index: usize,
    value: f64,
    at_tick: Option<u64>,
    /// Once applied, its reply (sent after the sample's command, off the answer's path).
    reply: Option<ParamReply>,
}

/// A change applied, as the loop keeps it (the name is the owner's, by index).
#[derive(Debug, Clone, Copy)]
struct Applied {
    index: usize,
    value: f64,
    previous: f64,
    tick: u64,
    at_tick: Option<u64>,
}

/// An owner's parameter service and what it did.
pub struct Tuning {
    server: ParamServer,
    waiting: [Option<Waiting>; MAX_WAITING],
    queued: usize,
    to_answer: usize,
    applied: Vec<Applied>,
    /// When the loop last looked for requests, CLOCK_MONOTONIC ns.
    looked_at: u64,
    /// Changes applied beyond [`bridge::params::MAX_CHANGES_LISTED`].
    pub not_listed: u64,
    /// Requests refused: an unknown name, a value out of range, a tick passed, a full queue, a
    /// change the owner could not apply.
    pub refused: u64,
    /// Replies (or announcements of a change) that could not be sent, the asker gone or its
    /// buffer full, and requests that could not be read.
    pub replies_lost: u64,
}

impl Tuning {
    /// Tuning served by `server`.
    pub fn new(server: ParamServer) -> Self {
        Self {
            server,
            waiting: std::array::from_fn(|_| None),
            queued: 0,
            to_answer: 0,
            applied: Vec::with_capacity(bridge::params::MAX_CHANGES_LISTED),
            looked_at: 0,
            not_listed: 0,
            refused: 0,
            replies_lost: 0,
        }
    }

    /// [`Tuning::look`], if [`LOOK_EVERY_NS`] passed since the last look (`now_ns`: the time).
    #[inline]
    pub fn look_if_due<T: Tunable + ?Sized>(&mut self, law: &T, next_tick: u64, now_ns: u64) {
        if now_ns.saturating_sub(self.looked_at) >= LOOK_EVERY_NS {
            self.looked_at = now_ns;
            self.look(law, next_tick);
        }
    }

    /// Takes the requests waiting: a list or a read answered at once, a change checked and
    /// queued for its tick (`next_tick` is the next tick's).
    pub fn look<T: Tunable + ?Sized>(&mut self, law: &T, next_tick: u64) {
        for _ in 0..MAX_PER_LOOK {
            match self.server.receive() {
                Ok(Some(call)) => self.take(call, law, next_tick),
                Ok(None) => break,
                Err(_) => {
                    self.replies_lost += 1;
                    break;
                }
            }
        }
    }

    fn send(&mut self, call: &ParamCall, r: ParamReply) {
        if call.reply(r).is_err() {
            self.replies_lost += 1;
        }
    }

    fn refuse(&mut self, call: &ParamCall, mut r: ParamReply, status: u32) {
        self.refused += 1;
        r.status = status;
        self.send(call, r);
    }

    fn take<T: Tunable + ?Sized>(&mut self, call: ParamCall, law: &T, next_tick: u64) {
        let r = *call.request();
        let specs = law.parameters();
        if r.op == param_ops::LIST {
            if specs.is_empty() {
                self.send(&call, ParamReply { count: 0, ..ParamReply::default() });
            }
            for (i, s) in specs.iter().enumerate() {
                let mut reply = ParamReply::about(s, law.parameter(s.name).unwrap_or(f64::NAN));
                (reply.index, reply.count) = (i as u32, specs.len() as u32);
                self.send(&call, reply);
            }
            return;
        }
        let asked = ParamReply { name: r.name, count: 1, ..ParamReply::default() };
        let found = params::text(&r.name).and_then(|n| specs.iter().position(|s| s.name == n));
        let Some(index) = found.filter(|_| matches!(r.op, param_ops::GET | param_ops::SET)) else {
            let status = if found.is_none() { param_status::UNKNOWN } else { param_status::REFUSED };
            return self.refuse(&call, asked, status);
        };
        let spec = &specs[index];
        let now = ParamReply::about(spec, law.parameter(spec.name).unwrap_or(f64::NAN));
        if r.op == param_ops::GET {
            return self.send(&call, now);
        }
        if !spec.range.contains(r.value) {
            return self.refuse(&call, now, param_status::OUT_OF_RANGE);
        }
        let at_tick = (r.at_tick != NEXT_TICK).then_some(r.at_tick);
        let slot = self.waiting.iter().position(Option::is_none);
        match slot.filter(|_| at_tick.is_none_or(|t| t >= next_tick)) {
            Some(slot) => {
                self.waiting[slot] = Some(Waiting { call, index, value: r.value, at_tick, reply: None });
                self.queued += 1;
            }
            None => self.refuse(&call, ParamReply { tick: next_tick, ..now }, param_status::REFUSED),
        }
    }

    /// Before the owner's tick `seq`: applies the changes due at it (their answers wait for
    /// [`Tuning::answer_applied`]).
    #[inline]
    pub fn apply_due<T: Tunable + ?Sized>(&mut self, law: &mut T, seq: u64) {
        if self.queued == 0 {
            return;
        }
        for w in self.waiting.iter_mut().flatten() {
            if w.reply.is_some() || w.at_tick.is_some_and(|t| t > seq) {
                continue;
            }
            self.queued -= 1;
            self.to_answer += 1;
            let Some(spec) = law.parameters().get(w.index).copied() else {
                w.reply = Some(ParamReply { status: param_status::UNKNOWN, ..ParamReply::default() });
                continue;
            };
            let previous = law.parameter(spec.name).unwrap_or(f64::NAN);
            if !law.set_parameter(spec.name, w.value, seq) {
                self.refused += 1;
                w.reply =
                    Some(ParamReply { status: param_status::REFUSED, tick: seq, ..ParamReply::about(&spec, previous) });
                continue;
            }
            let change = Applied { index: w.index, value: w.value, previous, tick: seq, at_tick: w.at_tick };
            if self.applied.len() < self.applied.capacity() {
                self.applied.push(change);
            } else {
                self.not_listed += 1;
            }
            w.reply = Some(ParamReply {
                status: param_status::APPLIED,
                previous,
                tick: seq,
                ..ParamReply::about(&spec, w.value)
            });
        }
    }

    /// After the tick's output went: answers the changes applied to it.
    #[inline]
    pub fn answer_applied(&mut self) {
        if self.to_answer == 0 {
            return;
        }
        for slot in 0..MAX_WAITING {
            let Some(reply) = self.waiting[slot].as_ref().and_then(|w| w.reply) else { continue };
            if let Some(w) = self.waiting[slot].take() {
                self.to_answer -= 1;
                self.send(&w.call, reply);
                if reply.status == param_status::APPLIED && self.server.announce(&reply).is_err() {
                    self.replies_lost += 1;
                }
            }
        }
    }

    /// The changes applied, named by the owner's `specs` (for the summary, after the loop).
    pub fn changes(&self, specs: &[ParamSpec]) -> Vec<ParameterChange> {
        self.applied
            .iter()
            .map(|a| ParameterChange {
                name: specs.get(a.index).map_or_else(String::new, |s| s.name.to_string()),
                value: a.value,
                previous: a.previous.is_finite().then_some(a.previous),
                tick: a.tick,
                at_tick: a.at_tick,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

    use std::time::Duration;

    use super::{Tunable, Tuning};
    use crate::parameter_services::{ParamClient, ParamServer, collect_replies};
    use bridge::pacing::WaitMode;
    use bridge::params::{ParamRequest, ParamSpec, Range, param_status};
    use bridge::{ControllerEnd, Namespace};

    /// A law that lets `k` change but never says what it is.
    struct Unsaid(f64);

    const SPECS: [ParamSpec; 1] = [ParamSpec { name: "k", unit: "1", range: Range::Fraction }];

    impl Tunable for Unsaid {
        fn parameters(&self) -> &[ParamSpec] {
            &SPECS
        }

        fn parameter(&self, _name: &str) -> Option<f64> {
            None
        }

        fn set_parameter(&mut self, _name: &str, value: f64, _tick: u64) -> bool {
            self.0 = value;
            true
        }
    }

    #[test]
    // Through the service, in one process: a law that declares a parameter but does not say its
    // value is still tuned, and the value before is recorded as not said (null), never a number.
    fn a_value_the_law_does_not_say_is_recorded_as_not_said() {
        bridge::service::init_logging();
        let ns = Namespace::new(&format!("tuning-{}", std::process::id())).unwrap();
        let end = ControllerEnd::open(&ns, WaitMode::Spin).unwrap();
        let mut tuning = Tuning::new(ParamServer::controller(&end, &ns).unwrap());
        let client = ParamClient::open(&ns).unwrap();
        let mut law = Unsaid(0.1);
        let pending = client.send(ParamRequest::set("k", 0.5, None)).unwrap();
        tuning.look(&law, 7);
        tuning.apply_due(&mut law, 7);
        tuning.answer_applied();
        let replies = collect_replies(pending, Duration::from_secs(5)).unwrap();
        let r = replies[0].1[0];
        assert_eq!((r.status, r.value, r.tick, law.0), (param_status::APPLIED, 0.5, 7, 0.5));
        assert_eq!((r.previous_said(), r.was().as_str()), (None, "(was not said)"));
        let changes = tuning.changes(law.parameters());
        assert_eq!(changes[0].previous, None);
        let json = serde_json::to_value(&changes).unwrap();
        assert_eq!(json[0]["previous"], serde_json::Value::Null, "{json}");
        let back: Vec<bridge::params::ParameterChange> = serde_json::from_value(json).unwrap();
        assert_eq!(back, changes);
    }
}
