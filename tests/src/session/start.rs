//! Starting each process of a run from its typed arguments.

use std::time::Duration;

use anyhow::{Result, bail};
use bridge::service::Domain;
use bridge_runtime::relay::local::RelaySide;
use clap::ValueEnum;
use controller::realtime::OnPlantEnd;

use super::{ControllerSpec, Launch};
use crate::cmd;
use crate::cmd::relay::{RelayArgs, RelayRole};
use crate::launch::{self, Proc};

/// The two relays of a relayed run (none otherwise), the plant's then the controller's, each
/// doing `on_plant_end` at the run's end; the run's throw-away lab made first for a `tls/` link.
pub(super) fn start_relays(spec: &Launch, on_plant_end: OnPlantEnd) -> Result<Vec<Proc>> {
    let Some(link) = &spec.relay else { return Ok(Vec::new()) };
    if link.endpoint.starts_with("tls/") {
        bridge_runtime::relay::certs::generate(&certs_dir(spec))?;
    }
    [RelayRole::Plant, RelayRole::Controller]
        .into_iter()
        .map(|role| start_relay(spec, role, on_plant_end, &spec.dir))
        .collect()
}

/// The `ip` program (iproute2), which runs the controller's relay in a network namespace.
pub const IP: &str = "ip";

/// The run's lab (its CA and both relays' certificates), in its folder.
pub fn certs_dir(spec: &Launch) -> std::path::PathBuf {
    spec.dir.join("certs")
}

/// The relay of `role` in a relayed run, its summary and log (`relay_<side>.json`, `.log`) in
/// `dir`; it meets the other at the run's endpoint with the run's lab.
pub(crate) fn start_relay(
    spec: &Launch,
    role: RelayRole,
    on_plant_end: OnPlantEnd,
    dir: &std::path::Path,
) -> Result<Proc> {
    let Some(link) = &spec.relay else { bail!("a run without relays has no {role:?} relay") };
    let (side, listen, connect, relay_side, peer, domain) = match role {
        RelayRole::Plant => (
            "plant",
            Some(link.endpoint.clone()),
            None,
            RelaySide::Plant,
            RelaySide::Controller,
            bridge::service::domain().clone(),
        ),
        RelayRole::Controller => {
            let d = link.controller_domain.clone();
            ("controller", None, Some(link.endpoint.clone()), RelaySide::Controller, RelaySide::Plant, d)
        }
    };
    let tls =
        link.endpoint.starts_with("tls/").then(|| bridge_runtime::relay::certs::files(&certs_dir(spec), relay_side));
    let args = RelayArgs {
        namespace: spec.namespace().clone(),
        listen,
        connect,
        tls_cert: tls.as_ref().map(|f| f.cert.clone()),
        tls_key: tls.as_ref().map(|f| f.key.clone()),
        tls_ca: tls.as_ref().map(|f| f.ca.clone()),
        tls_peer_cn: tls.as_ref().map(|_| bridge_runtime::relay::certs::common_name(peer)),
        insecure: false,
        gen_certs: None,
        role: Some(role),
        summary: Some(dir.join(format!("{}.json", role.file_stem()))),
        on_plant_end,
        lease_ms: link.lease_ms,
    };
    let env = [(bridge::env::DOMAIN, domain.as_str().to_string())];
    let log = dir.join(format!("{}.log", role.file_stem()));
    let (hil, mut argv) = (launch::binary("hil")?, cmd::self_args(cmd::RELAY, &args)?);
    let name = format!("{side}'s relay");
    match (&link.controller_netns, role) {
        // `ip netns exec` enters the namespace and execs the relay: the process is the relay.
        (Some(netns), RelayRole::Controller) => {
            let mut wrapped = vec!["netns".to_string(), "exec".into(), netns.clone(), hil.display().to_string()];
            wrapped.append(&mut argv);
            Proc::spawn_env(&name, std::path::Path::new(IP), &wrapped, &env, &log)
        }
        _ => Proc::spawn_env(&name, &hil, &argv, &env, &log),
    }
}

/// The controller's domain: its own in a relayed run, hil's otherwise.
fn controller_domain(spec: &Launch) -> Domain {
    match &spec.relay {
        Some(link) => link.controller_domain.clone(),
        None => bridge::service::domain().clone(),
    }
}

/// The plant of `spec`, its summary and files in the run folder.
pub(crate) fn start_plant(spec: &Launch) -> Result<Proc> {
    let mut a = spec.plant.clone();
    a.loop_args.domain.domain = bridge::service::domain().clone();
    a.start_timeout_s = 30.0;
    a.summary = Some(spec.dir.join("plant.json"));
    a.out = Some(spec.dir.clone());
    Proc::spawn("plant", &launch::binary("plant")?, &a.to_args()?, &spec.dir.join("plant.log"))
}

/// Ours with its flags (its law or an FMU), or the user's command with the run's environment.
pub(crate) fn start_controller(spec: &Launch, on_plant_end: OnPlantEnd) -> Result<Proc> {
    let summary = spec.dir.join("controller.json");
    let log = spec.dir.join("controller.log");
    if let ControllerSpec::Command(cmd) = &spec.controller {
        // A summary left by an earlier run in this folder must not pass for this one's.
        let _ = std::fs::remove_file(&summary);
        return Proc::spawn_shell("controller", cmd, &controller_env(spec, on_plant_end), &log);
    }
    let mut a = controller::cli::RunArgs::defaults()?;
    match &spec.controller {
        ControllerSpec::Ours { mode, .. } => a.mode = mode.clone(),
        ControllerSpec::Fmu { fmu, options, .. } => (a.fmu, a.fmu_options) = (Some(fmu.clone()), options.clone()),
        ControllerSpec::Command(_) => {}
    }
    let l = &mut a.runner.loop_args;
    (l.namespace, l.wait, l.cpu) = (spec.namespace().clone(), spec.plant.loop_args.wait, spec.controller.cpu());
    l.domain.domain = controller_domain(spec);
    a.runner.on_plant_end = on_plant_end;
    (a.runner.summary, a.runner.out) = (Some(summary), Some(spec.dir.clone()));
    Proc::spawn("controller", &launch::binary("controller")?, &a.to_args()?, &log)
}

/// What a controller started by command finds in its environment: everything it needs to join
/// the run ([`bridge::env::ALL`]).
pub fn controller_env(spec: &Launch, on_plant_end: OnPlantEnd) -> Vec<(&'static str, String)> {
    let end = on_plant_end.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default();
    let (summary, domain) = (spec.dir.join("controller.json"), controller_domain(spec));
    let env = bridge::env::ForController {
        namespace: spec.namespace(),
        domain: &domain,
        wait: spec.plant.loop_args.wait,
        on_plant_end: &end,
        summary: &summary,
        out: &spec.dir,
        rate_hz: spec.plant.rate_hz,
        excitation_hz: spec.plant.excitation.freq_hz,
    };
    env.vars().to_vec()
}

/// viz with its sink, once it has subscribed.
pub(crate) fn start_viz(spec: &Launch) -> Result<Option<Proc>> {
    let Some(viz) = &spec.viz else { return Ok(None) };
    let probe = bridge::service::SubscriberProbe::new(spec.namespace())?;
    let before = probe.sensor_subscribers()?;
    let mut a = viz.clone();
    (a.namespace, a.exit_on_end, a.summary) = (spec.namespace().clone(), true, Some(spec.dir.join("viz.json")));
    a.domain.domain = bridge::service::domain().clone();
    let mut p = Proc::spawn("viz", &launch::binary("viz")?, &a.to_args()?, &spec.dir.join("viz.log"))?;
    // Subscribed, not only started: a viz starved by a busy machine could otherwise subscribe
    // after the whole run.
    let since = std::time::Instant::now();
    while probe.sensor_subscribers()? <= before {
        if let Some(status) = p.try_wait()? {
            return Err(super::peers::gone_before_start("viz", &p, status));
        }
        if since.elapsed() > Duration::from_secs(30) {
            bail!("viz did not subscribe within 30 s; see {}", spec.dir.join("viz.log").display());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(Some(p))
}
