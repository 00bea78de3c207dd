//! The invariants a chaos round must keep, checked from its outcome: what the README promises
//! under signals, restarts, stalls and hostile clients.

use bridge::summary::{ControllerSummary, PlantSummary, RelaySummary, VizSummary};
use bridge_runtime::accounting::Accounting;

use super::ChaosSpec;
use super::faults::Fault;
use super::intruders::INTRUDERS;
use super::round::{Expect, Outcome, Plan};
use crate::cmd::relay::RelayRole;
use crate::spec::LoopTransport;

/// The invariants, by name.
pub const INVARIANTS: [&str; 10] = [
    "no_panic",
    "exit_status",
    "summaries_parse",
    "accounted",
    "kept_ticking",
    "safe_torque_held",
    "restart_clean",
    "fault_effect",
    "in_order",
    "intruders_refused",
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
    across_hosts(plan, out, &s, &mut broken);
    broken
}

/// The plant's `broken_s`: how long the loop was broken in the round (the replacing plant's
/// where the round replaced it).
pub fn outage_s(plan: &Plan, out: &Outcome) -> Option<f64> {
    let role = if plan.fault.replaces_plant() && out.error.is_none() { "restart/plant" } else { "plant" };
    bridge_runtime::files::read_json::<PlantSummary>(&plan.dir.join(format!("{role}.json"))).ok().map(|p| p.broken_s)
}

/// The round's relays' summaries, as they wrote them: each side's, then a replacing relay's.
pub fn relay_summaries(plan: &Plan) -> Vec<RelaySummary> {
    let mut roles: Vec<String> = [RelayRole::Plant, RelayRole::Controller].map(|r| r.file_stem().to_string()).to_vec();
    roles.extend(plan.fault.replaces_relay().map(|r| format!("restart/{}", r.file_stem())));
    roles.iter().filter_map(|r| bridge_runtime::files::read_json(&plan.dir.join(format!("{r}.json"))).ok()).collect()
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
    /// Across hosts: the relays, the plant's then the controller's (`None` for a replaced one);
    /// empty on one host.
    relays: Vec<Option<RelaySummary>>,
    /// A relay that replaced a killed one.
    restart_relay: Option<RelaySummary>,
    /// The intruders' own summaries.
    intruders: Vec<Option<RelaySummary>>,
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
            relays: if spec.transport == LoopTransport::Zenoh {
                [RelayRole::Plant, RelayRole::Controller]
                    .map(|r| {
                        let role = r.file_stem().to_string();
                        let whole = plan.fault.replaces_relay() != Some(r);
                        read(plan, &role, clean(&role), broken).filter(|_| whole)
                    })
                    .to_vec()
            } else {
                Vec::new()
            },
            restart_relay: plan.fault.replaces_relay().and_then(|r| {
                let role = format!("restart/{}", r.file_stem());
                read(plan, &role, clean(&role), broken)
            }),
            intruders: if plan.fault == Fault::IntruderRelay {
                INTRUDERS.map(|i| read(plan, &format!("{i}/relay"), true, broken)).to_vec()
            } else {
                Vec::new()
            },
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
    // One plant and one controller for the whole run, and one link between them (a replaced
    // relay is a plant gone and back to the controller, whose books start again): both sides'
    // books agree.
    let whole = !plan.fault.replaces_plant()
        && !plan.fault.replaces_controller()
        && plan.fault.replaces_relay().is_none()
        && plan.fault != Fault::LinkCut;
    if let (true, Some(p), Some(c)) = (whole, &s.plant, &s.controller) {
        report("plant and controller", Accounting::imbalances(p, c));
    }
    if let (true, Some(p), Some(v)) = (whole, &s.plant, &s.viz) {
        report("plant and viz", Accounting::viz_imbalances(p, v));
    }
    relays_accounted(s, whole, broken);
}

/// Across hosts: each relay forwards or counts every message it took; where no process or relay
/// was replaced, the identities across both relays hold too (the link delivers what was put on
/// it, the plant's relay took every sample the plant sent, the controller's every command).
fn relays_accounted(s: &Summaries, whole: bool, broken: &mut Vec<(&'static str, String)>) {
    if let (true, Some(p), [Some(rp), Some(rc)]) = (whole, &s.plant, s.relays.as_slice()) {
        let relays = [rp.clone(), rc.clone()];
        for i in crate::session::relay_imbalances_of(p, s.controller.as_ref(), &relays) {
            broken.push(("accounted", format!("across the relays: {i}")));
        }
        return;
    }
    for r in s.relays.iter().flatten().chain(s.restart_relay.iter()) {
        for (way, d) in [("outbound", &r.outbound), ("inbound", &r.inbound)] {
            if !d.balanced() {
                broken.push(("accounted", format!("the {} relay's {way} messages do not add up: {d:?}", r.side)));
            }
        }
    }
}

/// The plant that ran to its end ran every tick, and its run did not fail.
fn ticking(spec: &ChaosSpec, plan: &Plan, s: &Summaries, broken: &mut Vec<(&'static str, String)>) {
    let (p, duration) = if plan.fault.replaces_plant() {
        (&s.restart_plant, plan.restart_s(spec))
    } else {
        (&s.plant, plan.run_s(spec))
    };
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
        // Across hosts the plant sees no process of the controller's: a killed one is an outage
        // (safe_torque_held) and a new one serving (restart_clean).
        Fault::KillController if s.relays.is_empty() => {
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

/// Across hosts: while the link was broken the plant held its safe torque and then resumed on
/// the same controller's answers, none applied twice or out of order; an intruder got nowhere.
fn across_hosts(plan: &Plan, out: &Outcome, s: &Summaries, broken: &mut Vec<(&'static str, String)>) {
    if plan.fault.cuts_the_link() {
        if let Some(p) = &s.plant
            && (p.duplicate_commands > 0 || p.command_restarts > 0 || p.rejected_commands > 0)
        {
            let (d, r, j) = (p.duplicate_commands, p.command_restarts, p.rejected_commands);
            broken.push(("in_order", format!("{d} commands repeated, {r} numbered backwards, {j} refused")));
        }
        if out.watch.resumed_after_fault == 0 {
            broken.push(("safe_torque_held", "the plant never left its safe torque once the link was back".into()));
        }
    }
    if plan.fault == Fault::LinkCut {
        link_cut(plan, s, broken);
    }
    if plan.fault != Fault::IntruderRelay {
        return;
    }
    for (name, r) in INTRUDERS.iter().zip(&s.intruders) {
        if let Some(r) = r
            && (r.links > 0 || r.inbound.received > 0 || r.outbound.forwarded > 0 || r.peer_identity.is_some())
        {
            let (l, i, o) = (r.links, r.inbound.received, r.outbound.forwarded);
            let who = r.peer_identity.as_deref().unwrap_or("none");
            broken.push(("intruders_refused", format!("{name}: {l} links, {i} messages in, {o} out, peer {who}")));
        }
    }
    let expected = bridge_runtime::relay::certs::common_name(bridge_runtime::relay::local::RelaySide::Controller);
    if let Some(Some(rp)) = s.relays.first()
        && (rp.links != 1 || rp.peer_identity.as_deref() != Some(expected.as_str()))
    {
        let who = rp.peer_identity.as_deref().unwrap_or("none");
        broken.push(("intruders_refused", format!("the plant's relay: {} links, peer {who}", rp.links)));
    }
    // Each intruder tried at least once, and its handshake was refused and counted.
    if let Some(Some(rp)) = s.relays.first()
        && rp.refused_handshakes < INTRUDERS.len() as u64
    {
        let n = rp.refused_handshakes;
        broken
            .push(("intruders_refused", format!("the plant's relay counted {n} refused handshakes of two intruders")));
    }
    if let Some(p) = &s.plant
        && p.rejected_commands > 0
    {
        broken.push(("intruders_refused", format!("the plant refused {} commands", p.rejected_commands)));
    }
}

/// A cut well beyond the link's lease closes the session on both sides, and the connecting
/// relay links again (a shorter one may close it too: the side whose carrier went down sees its
/// sends fail). Neither side's link delivers more than the other put on it.
fn link_cut(plan: &Plan, s: &Summaries, broken: &mut Vec<(&'static str, String)>) {
    let lease_s = super::cut::CUT_LEASE_MS as f64 * 1e-3;
    let [Some(rp), Some(rc)] = s.relays.as_slice() else { return };
    let lost = rp.link_losses.min(rc.link_losses);
    if plan.away_s > 1.5 * lease_s && (lost == 0 || rc.links < 2) {
        let (l, n) = (lost, rc.links);
        broken.push(("fault_effect", format!("a {:.2} s cut beyond the lease: {l} losses, {n} links", plan.away_s)));
    }
    let data_out = |d: &bridge::summary::RelayDirection| d.forwarded.saturating_sub(d.handshakes_forwarded);
    let data_in = |d: &bridge::summary::RelayDirection| d.received.saturating_sub(d.handshakes);
    for (what, put, arrived) in [
        ("samples", data_out(&rp.outbound), data_in(&rc.inbound)),
        ("commands", data_out(&rc.outbound), data_in(&rp.inbound)),
    ] {
        if arrived > put {
            broken.push(("accounted", format!("{arrived} {what} arrived over the link, {put} put on it")));
        }
    }
}
