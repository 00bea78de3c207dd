//! A real-time scenario's process events (`[[event]]`), as `hil chaos` applies them: the
//! controller killed (`kill -9`) and restarted after a while, restarted (SIGTERM, then a new
//! one), the controller or the plant stopped (SIGSTOP) for a span, or one of the controller's
//! parameters set (live tuning, as `hil tune set`). Each is applied at its
//! time after the plant's first tick and logged with the simulated time of the tick then due.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use crate::launch::Proc;
use crate::session::{Launch, Running};

/// Most events a scenario holds.
pub const MAX_EVENTS: usize = 64;

/// What an event does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    /// SIGKILL, and a new controller `restart_after_s` later.
    Kill,
    /// SIGTERM, and a new controller at once.
    Restart,
    /// SIGSTOP for `duration_s`, then SIGCONT.
    Stop,
    /// Sets `parameter` to `value` through its owner's parameter service (the target's: the
    /// controller's law, the plant's excitation and safe torque), as `hil tune set` does.
    Set,
}

/// Whom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// The controller under test.
    Controller,
    /// The plant (`stop` and `set` only: a killed plant takes the run's summary with it).
    Plant,
}

impl Target {
    /// Its parameter service's owner ([`bridge::service::PARAM_OWNERS`]).
    pub fn owner(self) -> &'static str {
        match self {
            Self::Controller => "controller",
            Self::Plant => "plant",
        }
    }
}

/// One event, as the file gives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Event {
    /// A name the expectations refer to (`after = "kill1"`).
    #[serde(default)]
    pub name: Option<String>,
    /// When, s after the plant's first tick.
    pub at_s: f64,
    /// What.
    pub action: Action,
    /// Whom.
    pub target: Target,
    /// `kill`: the new controller starts this long after, s.
    #[serde(default)]
    pub restart_after_s: Option<f64>,
    /// `stop`: how long, s.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// `set`: the parameter (`hil tune list` names them).
    #[serde(default)]
    pub parameter: Option<String>,
    /// `set`: its new value, in its unit.
    #[serde(default)]
    pub value: Option<f64>,
}

/// An event as it was applied.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct EventTaken {
    /// Its name, if it has one.
    pub name: Option<String>,
    /// What.
    pub action: Action,
    /// Whom.
    pub target: Target,
    /// When the file put it, s.
    pub at_s: f64,
    /// The simulated time of the tick due when it was applied, s (a `set`: of the tick its
    /// owner applied it at).
    pub sim_time_s: f64,
    /// A `set`: the tick its owner applied it at.
    #[serde(default)]
    pub tick: Option<u64>,
}

impl Event {
    /// How long it lasts, s (till the new controller starts, or the stop ends).
    pub fn span_s(&self) -> f64 {
        match self.action {
            Action::Kill => self.restart_after_s.unwrap_or(0.0),
            Action::Stop => self.duration_s.unwrap_or(0.0),
            Action::Restart | Action::Set => 0.0,
        }
    }

    /// A `set`'s parameter and value, and its owner the target.
    fn check_set(&self, target: Target) -> Result<(), String> {
        let plants = self.parameter.as_deref().is_some_and(|p| plant::realtime::knobs::NAMES.contains(&p));
        if plants != (target == Target::Plant) {
            let (p, whose) = (self.parameter.as_deref().unwrap_or(""), if plants { "plant" } else { "controller" });
            return Err(format!("`set` of `{p}`: it is the {whose}'s parameter (`target = \"{whose}\"`)"));
        }
        match (&self.parameter, self.value) {
            (Some(p), Some(v))
                if !p.is_empty() && p.len() <= bridge::params::NAME_LEN && p.is_ascii() && v.is_finite() =>
            {
                Ok(())
            }
            (Some(p), Some(v)) => {
                Err(format!("`set` of `{p}` = {v}: a name of at most 32 ASCII characters, a finite value"))
            }
            _ => Err("`set` needs `parameter` and `value`".into()),
        }
    }

    /// Checks it against the run's length and the event before it.
    pub fn check(&self, duration_s: f64, before: Option<&Event>) -> Result<(), String> {
        let positive = |key: &str, v: Option<f64>| match v {
            Some(v) if v.is_finite() && v > 0.0 => Ok(()),
            Some(v) => Err(format!("`{key}` must be positive and finite, got {v}")),
            None => Err(format!("`{:?}` needs `{key}`", self.action).to_lowercase()),
        };
        match (self.action, self.target) {
            (Action::Kill, Target::Controller) => positive("restart_after_s", self.restart_after_s)?,
            (Action::Stop, _) => positive("duration_s", self.duration_s)?,
            (Action::Restart, Target::Controller) => {}
            (Action::Set, target) => self.check_set(target)?,
            (_, Target::Plant) => {
                return Err("a plant can only be stopped or set (`action = \"stop\"` or `\"set\"`)".into());
            }
        }
        if self.action != Action::Set && (self.parameter.is_some() || self.value.is_some()) {
            return Err("`parameter` and `value` go with `action = \"set\"` only".into());
        }
        let extra = |key: &str, v: Option<f64>, wanted: bool| match (v, wanted) {
            (Some(_), false) => {
                Err(format!("`{key}` does not go with `action = \"{:?}\"`", self.action).to_lowercase())
            }
            _ => Ok(()),
        };
        extra("restart_after_s", self.restart_after_s, self.action == Action::Kill)?;
        extra("duration_s", self.duration_s, self.action == Action::Stop)?;
        if !(self.at_s.is_finite() && self.at_s >= 0.0 && self.at_s + self.span_s() < duration_s) {
            return Err(format!("`at_s` = {} s: the event must end before the run does ({duration_s} s)", self.at_s));
        }
        if let Some(b) = before
            && self.at_s < b.at_s + b.span_s()
        {
            return Err(format!("`at_s` = {} s is before the event before it ends", self.at_s));
        }
        Ok(())
    }
}

/// The events applied to a run.
pub struct Applied {
    /// Each as taken (`sim_time_s` once [`Applied::place`] placed it).
    pub taken: Vec<EventTaken>,
    /// When each was applied, CLOCK_MONOTONIC ns.
    pub applied_ns: Vec<u64>,
    /// Whether the controller was replaced.
    pub replaced: bool,
}

impl Applied {
    /// The events' simulated times: the tick due when each was applied, from the plant's
    /// schedule (tick 0 due at `first_tick_ns`, a tick every `period_ns`, the slots its stalls
    /// skipped, `stall_log`, not simulated).
    pub fn place(&mut self, first_tick_ns: u64, period_ns: u64, stall_log: &[[u64; 2]]) {
        for (e, ns) in self.taken.iter_mut().zip(&self.applied_ns) {
            let slot = ns.saturating_sub(first_tick_ns) / period_ns.max(1);
            let tick = e.tick.unwrap_or_else(|| tick_of_slot(slot, stall_log));
            e.sim_time_s = (tick * period_ns) as f64 * 1e-9;
        }
    }
}

/// The tick due at schedule slot `slot`: each stall (the tick after it, the slots it skipped)
/// moved the ticks after it on by its slots; a slot inside a stall is the tick after it.
fn tick_of_slot(slot: u64, stall_log: &[[u64; 2]]) -> u64 {
    let mut skipped = 0;
    for &[tick, slots] in stall_log {
        if tick + skipped > slot {
            break;
        }
        if tick + skipped + slots > slot {
            return tick;
        }
        skipped += slots;
    }
    slot - skipped
}

/// Applies `events` to the run, in order; `launch` is the run's (a new controller runs in a
/// folder `restart-N` of its own).
pub fn apply(events: &[Event], running: &mut Running<'_>, launch: &Launch) -> Result<Applied> {
    let started = wait_for_first_tick(&launch.dir.join("plant.log"), Duration::from_secs(30))?;
    let mut out = Applied { taken: Vec::with_capacity(events.len()), applied_ns: Vec::new(), replaced: false };
    for (i, e) in events.iter().enumerate() {
        sleep_until(started + Duration::from_secs_f64(e.at_s));
        let applied_ns = bridge::clock::now_ns();
        let mut tick = None;
        let proc: &Proc = match e.target {
            Target::Controller => &running.controller,
            Target::Plant => &running.plant,
        };
        match e.action {
            Action::Stop => {
                proc.signal(libc::SIGSTOP);
                std::thread::sleep(Duration::from_secs_f64(e.span_s()));
                proc.signal(libc::SIGCONT);
            }
            Action::Set => tick = Some(set(e, launch)?),
            Action::Kill | Action::Restart => {
                proc.signal(if e.action == Action::Kill { libc::SIGKILL } else { libc::SIGTERM });
                running.controller.wait_timeout(Duration::from_secs(10))?;
                std::thread::sleep(Duration::from_secs_f64(e.span_s()));
                let again = Launch { dir: launch.dir.join(format!("restart-{}", i + 1)), ..launch.clone() };
                running.restart_controller(&again, controller::realtime::OnPlantEnd::Exit)?;
                out.replaced = true;
            }
        }
        out.taken.push(EventTaken {
            name: e.name.clone(),
            action: e.action,
            target: e.target,
            at_s: e.at_s,
            sim_time_s: 0.0,
            tick,
        });
        out.applied_ns.push(applied_ns);
    }
    Ok(out)
}

/// A `set` event, through its target's parameter service: the tick it applied at.
fn set(e: &Event, launch: &Launch) -> Result<u64> {
    let (Some(name), Some(value)) = (&e.parameter, e.value) else { bail!("`set` needs `parameter` and `value`") };
    let client = bridge_runtime::parameter_services::ParamClient::open(launch.namespace())?;
    let request = bridge::params::ParamRequest::set(name, value, None);
    let pending = client.send_to(e.target.owner(), request)?;
    let replies = bridge_runtime::parameter_services::collect_replies(pending, Duration::from_secs(2))?;
    applied_tick(e, replies.iter().flat_map(|(_, r)| r))
}

/// A lock-step run's `set` events, sent before its plant starts, and the client they wait on.
pub struct Presets {
    _client: bridge_runtime::parameter_services::ParamClient,
    pending: Vec<Vec<bridge_runtime::parameter_services::ParamPending>>,
}

/// Lock-step: each `set` event sent, once the controller serves its parameters, for the tick of
/// its `at_s` (`at_s`·rate), so that the run repeats bit for bit; each is answered when its tick
/// comes ([`taken_presets`]).
pub fn preset(events: &[Event], launch: &Launch) -> Result<Presets> {
    let started = Instant::now();
    let client = loop {
        let c = bridge_runtime::parameter_services::ParamClient::open(launch.namespace())?;
        if c.owners().contains(&"controller") {
            break c;
        }
        if started.elapsed() > Duration::from_secs(20) {
            bail!("the controller did not serve its parameters within 20 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut pending = Vec::with_capacity(events.len());
    for e in events {
        let (Some(name), Some(value)) = (&e.parameter, e.value) else { bail!("`set` needs `parameter` and `value`") };
        let at_tick = (e.at_s * launch.plant.rate_hz).round() as u64;
        let request = bridge::params::ParamRequest::set(name, value, Some(at_tick));
        pending.push(client.send_to(e.target.owner(), request)?);
    }
    Ok(Presets { _client: client, pending })
}

/// The lock-step `set` events as taken: each at the tick its owner applied it at (a tick
/// every `period_ns`).
pub fn taken_presets(events: &[Event], presets: Presets, period_ns: u64) -> Result<Vec<EventTaken>> {
    let mut out = Vec::with_capacity(events.len());
    for (e, pending) in events.iter().zip(presets.pending) {
        let replies = bridge_runtime::parameter_services::collect_replies(pending, Duration::from_secs(2))?;
        let tick = applied_tick(e, replies.iter().flat_map(|(_, r)| r))?;
        let sim_time_s = (tick * period_ns) as f64 * 1e-9;
        let (name, action, target, at_s) = (e.name.clone(), e.action, e.target, e.at_s);
        out.push(EventTaken { name, action, target, at_s, sim_time_s, tick: Some(tick) });
    }
    Ok(out)
}

/// The tick a `set` applied at, from its owners' replies.
fn applied_tick<'a>(e: &Event, mut replies: impl Iterator<Item = &'a bridge::params::ParamReply>) -> Result<u64> {
    let name = e.parameter.as_deref().unwrap_or("?");
    match replies.find(|r| r.status != bridge::params::param_status::UNKNOWN) {
        Some(r) if r.status == bridge::params::param_status::APPLIED => Ok(r.tick),
        Some(r) => bail!("`set` of `{name}` = {:?} refused (status {}: out of range or refused)", e.value, r.status),
        None => bail!("`set`: no owner has a parameter `{name}`, or none answered"),
    }
}

/// Waits until the plant's log says it is running: its first tick is then due within 1 ms.
fn wait_for_first_tick(log: &Path, timeout: Duration) -> Result<Instant> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        let text = bridge_runtime::files::read_capped(log, 1 << 20).unwrap_or_default();
        if text.contains(": running") {
            return Ok(Instant::now());
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    bail!("the plant did not start within {timeout:?}; see {}", log.display())
}

fn sleep_until(t: Instant) {
    if let Some(d) = t.checked_duration_since(Instant::now()) {
        std::thread::sleep(d);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slot_maps_to_its_tick_past_the_stalls_before_it() {
        // A stall before tick 10 skipped 5 slots, one before tick 20 skipped 3.
        let log = [[10, 5], [20, 3]];
        let ticks: Vec<u64> = [0, 9, 10, 14, 15, 24, 25, 27, 28, 40].iter().map(|&s| tick_of_slot(s, &log)).collect();
        assert_eq!(ticks, [0, 9, 10, 10, 10, 19, 20, 20, 20, 32]);
        assert_eq!(tick_of_slot(7, &[]), 7);
    }
}
