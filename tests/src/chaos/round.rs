//! One chaos round: its plan drawn from the seed, its processes, its fault, and how each process
//! ended.

use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use bridge::Namespace;

use super::faults::{self, Fault, Hostile};
use super::watch::{WatchReport, Watcher};
use super::{ChaosSpec, Rng};
use crate::cmd::relay::RelayRole;
use crate::launch::Proc;
use crate::session::{self, ControllerSpec, Launch, Running};
use crate::spec::{RunSpec, VizSink};
use controller::realtime::OnPlantEnd;

/// The torque the plant holds while the controller is away, N·m (not the preload our
/// controller demands, so that the watcher can tell them apart).
pub const SAFE_TORQUE_NM: f64 = 0.0;
/// The plant's command limit, N·m (its default).
pub const COMMAND_LIMIT_NM: f64 = 18.0;

/// A round as drawn.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Its fault.
    pub fault: Fault,
    /// When the fault comes, s after the plant's first sample.
    pub at_s: f64,
    /// How long a stopped process stays stopped, a controller or relay away, or an intruder
    /// tries, s.
    pub away_s: f64,
    /// The relay a relay's fault strikes (across hosts).
    pub relay: RelayRole,
    /// The round, from 0.
    pub round: usize,
    /// The round's folder.
    pub dir: PathBuf,
}

impl Plan {
    /// Draws round `round`'s instant and length.
    pub fn draw(round: usize, fault: Fault, spec: &ChaosSpec, rng: &mut Rng) -> Self {
        // Early enough that a controller started after the fault has the last third of the run
        // to come up and serve the plant; late enough that the plant's watchdog (from 0.2 s) sees
        // a killed controller dead before a new one registers.
        let at_s = rng.range(0.2, 0.45) * spec.round_s;
        let away_s = match fault {
            Fault::StopPlant
            | Fault::StopController
            | Fault::StopViz
            | Fault::KillController
            | Fault::RestartController
            | Fault::HostileCommands
            | Fault::KillRelayPlantSide
            | Fault::KillRelayControllerSide
            | Fault::StopRelay => rng.range(0.05, 0.25) * spec.round_s,
            Fault::IntruderRelay => rng.range(0.3, 0.5) * spec.round_s,
            // On both sides of the round's lease.
            Fault::LinkCut => rng.range(0.2, 2.5) * super::cut::CUT_LEASE_MS as f64 * 1e-3,
            _ => 0.0,
        };
        let relay = match fault {
            Fault::KillRelayControllerSide => RelayRole::Controller,
            Fault::StopRelay if rng.below(2) == 1 => RelayRole::Controller,
            _ => RelayRole::Plant,
        };
        Self { fault, at_s, away_s, relay, round, dir: spec.dir.join(format!("round-{round:04}-{}", fault.name())) }
    }

    /// The round's plant run time, s: a link's cut or a relay's replacement also has the time
    /// for the relays to link again after it (the connecting one retries about once a second);
    /// a controller's replacement has `START_S` more to come up in, on a busy host.
    pub fn run_s(&self, spec: &ChaosSpec) -> f64 {
        match self.fault {
            Fault::LinkCut | Fault::KillRelayPlantSide | Fault::KillRelayControllerSide => {
                spec.round_s + self.away_s + 3.0
            }
            f if f.replaces_controller() => spec.round_s + START_S,
            _ => spec.round_s,
        }
    }

    /// The run time of a plant that replaces the round's, s.
    pub fn restart_s(&self, spec: &ChaosSpec) -> f64 {
        (spec.round_s - self.at_s).max(0.5)
    }
}

/// How long a replacement controller may take, beyond the run's last third, to exit the old one
/// and start, s: a loaded host has taken more than the third of a 1 s round.
const START_S: f64 = 0.5;

/// What a process should have done.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    /// Exit 0.
    Clean,
    /// Killed by SIGKILL.
    Killed,
    /// Refused to start: exit 1 or 2, with one error line containing this.
    Refused(&'static str),
    /// A user's program: its status is reported, not checked.
    Unchecked,
}

/// How one process ended.
#[derive(Debug)]
pub struct Exited {
    /// Which it was (`plant`, `restart/controller`, ...).
    pub role: String,
    /// Its exit status (none if it had to be killed after its time).
    pub status: Option<ExitStatus>,
    /// What it should have done.
    pub expect: Expect,
    /// Its log.
    pub log: PathBuf,
}

/// A round's outcome.
#[derive(Debug, Default)]
pub struct Outcome {
    /// Every process of the round.
    pub exits: Vec<Exited>,
    /// What the watcher saw.
    pub watch: WatchReport,
    /// What the hostile client sent.
    pub hostile: Option<Hostile>,
    /// The round could not be run as planned (a process never came up).
    pub error: Option<String>,
    /// Why the round was not run (its fault cannot be made on this machine).
    pub skipped: Option<String>,
}

/// The round's run, in `dir`, for `duration_s`: a [`RunSpec`] prepared as `hil run`'s are.
pub fn run_spec(spec: &ChaosSpec, dir: &Path, duration_s: f64) -> Result<Launch> {
    let controller = spec.under_test.or(ControllerSpec::ours(&controller::Mode::Passive { torque_nm: 1.0 }))?;
    let mut run = RunSpec::for_sweep(&spec.namespace, dir.to_path_buf(), &controller)?;
    (run.rate_hz, run.duration_s, run.wait) = (spec.rate_hz, duration_s, spec.wait.into());
    (run.safe_torque_nm, run.viz, run.transport) = (Some(SAFE_TORQUE_NM), VizSink::Save, spec.transport);
    let mut launch = run.prepare()?.launch;
    // The round's watcher is an observer that stays until the round's end: the plant must not
    // wait for it to leave.
    launch.plant.end_linger_s = 0.0;
    Ok(launch)
}

/// A process of the round started after it began: its run in `dir`, on the round's link (the
/// controller's domain and the relays' endpoint, across hosts).
fn later_spec(spec: &ChaosSpec, procs: &Running<'_>, dir: &Path, duration_s: f64) -> Result<Launch> {
    Ok(Launch { relay: procs.launch().relay.clone(), ..run_spec(spec, dir, duration_s)? })
}

/// Runs one round.
pub fn run(spec: &ChaosSpec, plan: &Plan) -> Result<Outcome> {
    std::fs::create_dir_all(&plan.dir).with_context(|| format!("creating {}", plan.dir.display()))?;
    let ns = Namespace::new(&spec.namespace)?;
    let mut out = Outcome::default();
    if plan.fault == Fault::StrayService {
        refuse_stray(spec, plan, &ns, &mut out)?;
    }
    let netns = match plan.fault {
        Fault::LinkCut => match super::cut::Netns::make(plan.round) {
            Ok(n) => Some(n),
            Err(why) => return Ok(Outcome { skipped: Some(why), ..Outcome::default() }),
        },
        _ => None,
    };
    let watcher = Watcher::start(&ns, SAFE_TORQUE_NM, COMMAND_LIMIT_NM)?;
    let mut rs = run_spec(spec, &plan.dir, plan.run_s(spec))?;
    if let (Some(n), Some(link)) = (&netns, rs.relay.as_mut()) {
        (link.endpoint, link.controller_netns) = (n.endpoint()?, Some(n.name.clone()));
        link.lease_ms = super::cut::CUT_LEASE_MS;
    }
    let mut procs = session::start_with(&rs, OnPlantEnd::Wait)?;
    if procs.viz.is_none() {
        bail!("a chaos round runs viz");
    }
    if !watcher.wait_for_samples(Duration::from_secs(30)) {
        out.error = Some(format!("the run never started; see {}", plan.dir.display()));
    } else {
        std::thread::sleep(Duration::from_secs_f64(plan.at_s));
        watcher.mark_fault();
        match &netns {
            Some(n) => {
                n.cut(true)?;
                std::thread::sleep(Duration::from_secs_f64(plan.away_s));
                n.cut(false)?;
            }
            None => apply(spec, plan, &ns, &mut procs, &mut out)?,
        }
    }
    end(spec, plan, procs, &mut out)?;
    out.watch = watcher.finish();
    Ok(out)
}

/// The stray service: the plant and our controller must refuse it, naming the setting.
fn refuse_stray(spec: &ChaosSpec, plan: &Plan, ns: &Namespace, out: &mut Outcome) -> Result<()> {
    let stray = faults::stray_service(ns)?;
    // In the stray service's domain, across hosts too.
    let rs = Launch { relay: None, ..run_spec(spec, &plan.dir.join("refused"), spec.round_s)? };
    std::fs::create_dir_all(&rs.dir)?;
    let expect = if spec.under_test.our_runner() { Expect::Refused("max_publishers") } else { Expect::Unchecked };
    for (role, mut p, expect) in [
        ("refused/plant", session::start_plant(&rs)?, Expect::Refused("max_publishers")),
        ("refused/controller", session::start_controller(&rs, OnPlantEnd::Wait)?, expect),
    ] {
        let status = wait_or_stop(&mut p, Duration::from_secs(20))?;
        out.exits.push(Exited { role: role.into(), status, expect, log: rs.dir.join(format!("{}.log", p.name)) });
    }
    drop(stray);
    Ok(())
}

fn controller_expect(spec: &ChaosSpec) -> Expect {
    if spec.under_test.our_runner() { Expect::Clean } else { Expect::Unchecked }
}

/// Applies the round's fault to the running loop.
fn apply(spec: &ChaosSpec, plan: &Plan, ns: &Namespace, procs: &mut Running<'_>, out: &mut Outcome) -> Result<()> {
    let away = Duration::from_secs_f64(plan.away_s);
    let pause = |p: &Proc| {
        p.signal(libc::SIGSTOP);
        std::thread::sleep(away);
        p.signal(libc::SIGCONT);
    };
    let restart_dir = plan.dir.join("restart");
    match plan.fault {
        Fault::StopPlant => pause(&procs.plant),
        Fault::StopController => pause(&procs.controller),
        Fault::StopViz => procs.viz.iter().for_each(pause),
        Fault::KillViz => procs.viz.iter().for_each(|v| v.signal(libc::SIGKILL)),
        Fault::KillPlant | Fault::RestartPlant => {
            let (sig, expect) = if plan.fault == Fault::KillPlant {
                (libc::SIGKILL, Expect::Killed)
            } else {
                (libc::SIGTERM, Expect::Clean)
            };
            procs.plant.signal(sig);
            let status = procs.plant.wait_timeout(Duration::from_secs(10))?;
            out.exits.push(Exited { role: "plant".into(), status, expect, log: plan.dir.join("plant.log") });
            procs.restart_plant(&later_spec(spec, procs, &restart_dir, plan.restart_s(spec))?)?;
        }
        Fault::KillController | Fault::RestartController | Fault::HostileCommands => {
            let (sig, expect) = if plan.fault == Fault::KillController {
                (libc::SIGKILL, Expect::Killed)
            } else {
                (libc::SIGTERM, controller_expect(spec))
            };
            procs.controller.signal(sig);
            let status = procs.controller.wait_timeout(Duration::from_secs(10))?;
            out.exits.push(Exited { role: "controller".into(), status, expect, log: plan.dir.join("controller.log") });
            if plan.fault == Fault::HostileCommands {
                let mut rng = Rng::new(plan.at_s.to_bits());
                out.hostile = Some(faults::hostile(ns, plan.away_s, &mut rng)?);
            } else {
                std::thread::sleep(away);
            }
            let launch = later_spec(spec, procs, &restart_dir, spec.round_s)?;
            procs.restart_controller(&launch, OnPlantEnd::Wait)?;
        }
        Fault::SecondController => {
            let dir = plan.dir.join("second");
            std::fs::create_dir_all(&dir)?;
            // Ours, whoever the controller under test is: the bench must refuse a second one.
            let rs = Launch {
                controller: ControllerSpec::ours(&controller::Mode::Passive { torque_nm: 1.0 }),
                ..later_spec(spec, procs, &dir, spec.round_s)?
            };
            let mut second = session::start_controller(&rs, OnPlantEnd::Wait)?;
            let status = wait_or_stop(&mut second, Duration::from_secs(20))?;
            let expect = Expect::Refused("another controller");
            out.exits.push(Exited {
                role: "second/controller".into(),
                status,
                expect,
                log: dir.join("controller.log"),
            });
        }
        Fault::StrayService => {}
        Fault::KillRelayPlantSide | Fault::KillRelayControllerSide => {
            let relay = relay_of(procs, plan.relay)?;
            relay.signal(libc::SIGKILL);
            let status = relay.wait_timeout(Duration::from_secs(10))?;
            let role = plan.relay.file_stem().to_string();
            out.exits.push(Exited { log: plan.dir.join(format!("{role}.log")), role, status, expect: Expect::Killed });
            std::thread::sleep(away);
            procs.restart_relay(plan.relay, OnPlantEnd::Wait, &restart_dir)?;
        }
        Fault::StopRelay => pause(relay_of(procs, plan.relay)?),
        Fault::IntruderRelay => out.exits.extend(super::intruders::intrude(plan, procs.launch(), away)?),
        Fault::LinkCut => bail!("a link's cut is made by the round, on its network namespace"),
    }
    Ok(())
}

/// The round's relay of `role`.
fn relay_of<'p>(procs: &'p mut Running<'_>, role: RelayRole) -> Result<&'p mut Proc> {
    procs.relay_mut(role).context("a fault of the relays in a round without relays")
}

/// Waits for the plant, then stops the controller and viz; records how each ended.
fn end(spec: &ChaosSpec, plan: &Plan, mut procs: Running<'_>, out: &mut Outcome) -> Result<()> {
    let replaced_plant = plan.fault.replaces_plant() && out.error.is_none();
    let replaced_controller = plan.fault.replaces_controller() && out.error.is_none();
    let prefix = |replaced: bool| if replaced { "restart/" } else { "" };
    let (plant_role, controller_role) = (prefix(replaced_plant), prefix(replaced_controller));
    let budget = Duration::from_secs_f64(plan.run_s(spec) + 30.0);
    let status = wait_or_stop(&mut procs.plant, budget)?;
    let log = |role: &str| plan.dir.join(format!("{role}.log"));
    let role = format!("{plant_role}plant");
    out.exits.push(Exited { log: log(&role), role, status, expect: Expect::Clean });
    procs.controller.terminate();
    let status = wait_or_stop(&mut procs.controller, Duration::from_secs(10))?;
    let role = format!("{controller_role}controller");
    out.exits.push(Exited { log: log(&role), role, status, expect: controller_expect(spec) });
    for role in [RelayRole::Plant, RelayRole::Controller] {
        let Some(relay) = procs.relay_mut(role) else { break };
        relay.terminate();
        let status = wait_or_stop(relay, Duration::from_secs(10))?;
        let prefix = if plan.fault.replaces_relay() == Some(role) && out.error.is_none() { "restart/" } else { "" };
        let role = format!("{prefix}{}", role.file_stem());
        out.exits.push(Exited { log: log(&role), role, status, expect: Expect::Clean });
    }
    if spec.under_test.controller_fmu.is_some() {
        // What a controller killed in the round left of its FMU.
        controller::fmu::unpack::remove_left_in(&plan.dir);
    }
    let Some(viz) = procs.viz.as_mut() else { bail!("a chaos round runs viz") };
    if plan.fault != Fault::KillViz {
        viz.terminate();
    }
    let status = wait_or_stop(viz, Duration::from_secs(30))?;
    let expect = if plan.fault == Fault::KillViz { Expect::Killed } else { Expect::Clean };
    out.exits.push(Exited { role: "viz".into(), status, expect, log: log("viz") });
    if let Some(link) = &procs.launch().relay {
        // The round's controller domain, all its processes gone (a killed one's leftovers too).
        let _ = bridge_runtime::machine::remove_domain(&link.controller_domain);
    }
    Ok(())
}

/// Waits up to `budget` for `p`; past it, kills it and returns no status (it did not end).
fn wait_or_stop(p: &mut Proc, budget: Duration) -> Result<Option<ExitStatus>> {
    let status = p.wait_timeout(budget)?;
    if status.is_none() {
        p.stop(Duration::from_secs(2)).ok();
    }
    Ok(status)
}
