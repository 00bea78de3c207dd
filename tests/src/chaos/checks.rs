//! The invariants a chaos round must keep, checked from its outcome: what the README promises
//! under signals, restarts, stalls and hostile clients.

use bridge::summary::{ControllerSummary, PlantSummary, VizSummary};
use bridge_runtime::accounting::Accounting;

use super::ChaosSpec;
use super::faults::Fault;
use super::round::{Expect, Outcome, Plan};

/// The invariants, by name.
pub const INVARIANTS: [&str; 8] = [
    "no_panic",
    "exit_status",
    "summaries_parse",
    "accounted",
    "kept_ticking",
    "safe_torque_held",
    "restart_clean",
    "fault_effect",
];

/// The broken invariants of a round: (name, what was found).
pub fn check(spec: &ChaosSpec, plan: &Plan, out: &Outcome) -> Vec<(&'static str, String)> {
    let mut broken = Vec::new();
    if let Some(e) = &out.error {
        broken.push(("kept_ticking", e.clone()));
    }
    processes(out, &mut broken);
    let s = Summaries::read(spec, plan, out, &mut broken);
    accounted(plan, &s, &mut broken);
    ticking(spec, plan, &s, &mut broken);
    safe_torque(plan, out, &s, &mut broken);
    restarts(plan, &s, &mut broken);
    effects(plan, out, &s, &mut broken);
    broken
}

/// No panic, and every exit status as documented.
fn processes(out: &Outcome, broken: &mut Vec<(&'static str, String)>) {
    for e in &out.exits {
        let log = std::fs::read_to_string(&e.log).unwrap_or_default();
        let code = e.status.and_then(|s| s.code());
        if code == Some(101) || log.contains("panicked at") {
            broken.push(("no_panic", format!("{} panicked; see {}", e.role, e.log.display())));
        }
        let signal = e.status.and_then(|s| std::os::unix::process::ExitStatusExt::signal(&s));
        let ok = match e.expect {
            Expect::Clean => code == Some(0),
            Expect::Killed => signal == Some(libc::SIGKILL),
            Expect::Refused(text) => {
                let errors: Vec<&str> = log.lines().filter(|l| l.contains("error")).collect();
                matches!(code, Some(1 | 2)) && errors.len() == 1 && errors[0].contains(text)
            }
            Expect::Unchecked => true,
        };
        if !ok {
            let status = e.status.map_or("still running after its time".to_string(), |s| s.to_string());
            broken.push((
                "exit_status",
                format!("{} {status}, expected {:?}; see {}", e.role, e.expect, e.log.display()),
            ));
        }
    }
}

/// The summaries a round leaves.
struct Summaries {
    plant: Option<PlantSummary>,
    restart_plant: Option<PlantSummary>,
    controller: Option<ControllerSummary>,
    restart_controller: Option<ControllerSummary>,
    viz: Option<VizSummary>,
}

impl Summaries {
    fn read(spec: &ChaosSpec, plan: &Plan, out: &Outcome, broken: &mut Vec<(&'static str, String)>) -> Self {
        let clean = |role: &str| out.exits.iter().any(|e| e.role == role && e.expect == Expect::Clean);
        let ours = spec.under_test.our_runner();
        Self {
            plant: read(plan, "plant", clean("plant"), broken),
            restart_plant: read(plan, "restart/plant", clean("restart/plant"), broken),
            controller: read(plan, "controller", ours && clean("controller"), broken),
            restart_controller: read(plan, "restart/controller", ours && clean("restart/controller"), broken),
            viz: read(plan, "viz", clean("viz"), broken),
        }
    }
}

/// The summary `<role>.json` of the round: a failure to read it is broken when it was required
/// or is there but does not parse.
fn read<T: serde::de::DeserializeOwned>(
    plan: &Plan,
    role: &str,
    required: bool,
    broken: &mut Vec<(&'static str, String)>,
) -> Option<T> {
    let path = plan.dir.join(format!("{role}.json"));
    bridge_runtime::files::read_json(&path)
        .map_err(|e| {
            if required || path.exists() {
                broken.push(("summaries_parse", format!("{role}: {e}")));
            }
        })
        .ok()
}

/// Every sample and command in exactly one bucket, on each side that can tell.
fn accounted(plan: &Plan, s: &Summaries, broken: &mut Vec<(&'static str, String)>) {
    let mut report = |who: &str, imbalances: Vec<bridge_runtime::accounting::Imbalance>| {
        for i in imbalances {
            broken.push(("accounted", format!("{who}: {i}")));
        }
    };
    for (who, p) in [("plant", &s.plant), ("restart/plant", &s.restart_plant)] {
        if let Some(p) = p {
            report(who, Accounting::plant_imbalances(p));
        }
    }
    for (who, c) in [("controller", &s.controller), ("restart/controller", &s.restart_controller)] {
        if let Some(c) = c {
            report(who, Accounting::controller_imbalances(c));
        }
    }
    // One plant and one controller for the whole run: both sides' books agree.
    let whole = !plan.fault.replaces_plant() && !plan.fault.replaces_controller();
    if let (true, Some(p), Some(c)) = (whole, &s.plant, &s.controller) {
        report("plant and controller", Accounting::imbalances(p, c));
    }
    if let (true, Some(p), Some(v)) = (whole, &s.plant, &s.viz) {
        report("plant and viz", Accounting::viz_imbalances(p, v));
    }
}

/// The plant that ran to its end ran every tick, and its run did not fail.
fn ticking(spec: &ChaosSpec, plan: &Plan, s: &Summaries, broken: &mut Vec<(&'static str, String)>) {
    let (p, duration) =
        if plan.fault.replaces_plant() { (&s.restart_plant, plan.restart_s(spec)) } else { (&s.plant, spec.round_s) };
    let Some(p) = p else { return };
    let planned = (duration * spec.rate_hz).round() as u64;
    if p.cycles != planned || p.error.is_some() {
        broken.push(("kept_ticking", format!("{} of {planned} ticks, error {:?}", p.cycles, p.error)));
    }
}

/// No sample ever carried a torque the plant should not apply; while the controller was away
/// the plant held its safe torque.
fn safe_torque(plan: &Plan, out: &Outcome, s: &Summaries, broken: &mut Vec<(&'static str, String)>) {
    let w = &out.watch;
    if let Some(e) = &w.error {
        broken.push(("safe_torque_held", format!("the watcher failed: {e}")));
    }
    if w.violation_count > 0 {
        broken.push(("safe_torque_held", format!("{} samples, e.g. {}", w.violation_count, w.violations.join("; "))));
    }
    if plan.fault.controller_away() {
        let outages = s.plant.as_ref().map_or(0, |p| p.outages);
        if outages == 0 || w.safe_samples == 0 {
            broken.push((
                "safe_torque_held",
                format!("controller away: {outages} outages, {} safe samples seen", w.safe_samples),
            ));
        }
    }
}

/// A process started after a fault came up without any clean-up and served the loop.
fn restarts(plan: &Plan, s: &Summaries, broken: &mut Vec<(&'static str, String)>) {
    if plan.fault.replaces_plant() {
        match &s.restart_plant {
            Some(p) if p.on_time_commands > 0 => {}
            Some(p) => broken.push(("restart_clean", format!("the new plant got no command on time: {p:?}"))),
            None => broken.push(("restart_clean", "the new plant left no summary".into())),
        }
    }
    if plan.fault.replaces_controller() {
        let after = s.plant.as_ref().map_or(0, |p| p.outages);
        if let Some(c) = &s.restart_controller
            && c.commands_sent == 0
        {
            broken.push(("restart_clean", format!("the new controller sent nothing ({after} outages)")));
        }
    }
}

/// The fault did what it does: a stall is counted, an outage reported, hostile commands refused.
fn effects(plan: &Plan, out: &Outcome, s: &Summaries, broken: &mut Vec<(&'static str, String)>) {
    let p = s.plant.as_ref();
    let found = match plan.fault {
        Fault::StopPlant => p.map(|p| (p.stalls >= 1, format!("{} stalls", p.stalls))),
        Fault::KillController => {
            p.map(|p| (p.controller_deaths >= 1, format!("{} controller deaths", p.controller_deaths)))
        }
        Fault::HostileCommands => p.map(|p| {
            let refused = p.rejected_commands.saturating_add(p.duplicate_commands);
            let sent = out.hostile.map_or(0, |h| h.sent);
            (refused >= 1 && sent >= 1, format!("{sent} hostile commands sent, {refused} refused"))
        }),
        Fault::KillPlant | Fault::RestartPlant => s
            .controller
            .as_ref()
            .map(|c| (c.plant_runs >= 2, format!("the controller saw {} plant runs", c.plant_runs))),
        _ => None,
    };
    if let Some((false, what)) = found {
        broken.push(("fault_effect", what));
    }
}
