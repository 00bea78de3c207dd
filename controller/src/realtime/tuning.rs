//! Live tuning in the controller's loop: the parameter requests taken between samples (a few at
//! a time, so that a flood of them delays no answer), each change checked against its range and
//! applied just before the sample it applies from, answered with that sample's tick and kept
//! for the summary. Nothing here allocates once the loop runs.

use bridge::params::{self, NEXT_TICK, ParamReply, ParameterChange, param_ops, param_status};
use bridge::service::{ParamCall, ParamServer};

use crate::ControlLaw;

/// Most changes waiting for their tick.
const MAX_WAITING: usize = 16;
/// Most requests taken at one look.
const MAX_PER_LOOK: usize = 4;

/// A change waiting for its tick, or applied and waiting for its answer.
struct Waiting {
    call: ParamCall,
    /// The parameter, as an index into the law's [`ControlLaw::parameters`].
    index: usize,
    value: f64,
    at_tick: Option<u64>,
    /// Once applied, its reply (sent after the sample's command, off the answer's path).
    reply: Option<ParamReply>,
}

/// A change applied, as the loop keeps it (the name is the law's, by index).
#[derive(Debug, Clone, Copy)]
struct Applied {
    index: usize,
    value: f64,
    previous: f64,
    tick: u64,
    at_tick: Option<u64>,
}

/// The controller's parameter service and what it did.
pub(crate) struct Tuning {
    server: ParamServer,
    waiting: [Option<Waiting>; MAX_WAITING],
    queued: usize,
    to_answer: usize,
    applied: Vec<Applied>,
    /// Changes applied beyond [`bridge::params::MAX_CHANGES_LISTED`].
    pub not_listed: u64,
    /// Requests refused: an unknown name, a value out of range, a tick passed, a full queue.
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
            not_listed: 0,
            refused: 0,
            replies_lost: 0,
        }
    }

    /// Takes the requests waiting: a list or a read answered at once, a change checked and
    /// queued for its tick (`next_tick` is the next sample's).
    pub fn look<L: ControlLaw>(&mut self, law: &L, next_tick: u64) {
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

    fn take<L: ControlLaw>(&mut self, call: ParamCall, law: &L, next_tick: u64) {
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
        if spec.range.check(r.value).is_err() {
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

    /// Before the law steps sample `seq`: applies the changes due at it (their answers wait for
    /// [`Tuning::answer_applied`]).
    #[inline]
    pub fn apply_due<L: ControlLaw>(&mut self, law: &mut L, seq: u64) {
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
            law.set_parameter(spec.name, w.value);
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

    /// After the sample's command went: answers the changes applied to it.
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

    /// The changes applied, named (for the summary, after the loop).
    pub fn changes<L: ControlLaw>(&self, law: &L) -> Vec<ParameterChange> {
        let specs = law.parameters();
        self.applied
            .iter()
            .map(|a| ParameterChange {
                name: specs.get(a.index).map_or_else(String::new, |s| s.name.to_string()),
                value: a.value,
                previous: a.previous,
                tick: a.tick,
                at_tick: a.at_tick,
            })
            .collect()
    }
}
