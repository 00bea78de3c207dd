//! One run of the loop's processes (what `hil run` and every experiment and stress trial do):
//! plant and controller as separate OS processes, viz beside them if asked, their summaries
//! collected into one.
//!
//! - this module: [`Launch`], what a run starts, and [`Running`], a run going;
//! - [`start`]: starting each process from its typed arguments;
//! - [`summary`]: [`RunSummary`], the summaries joined (`summary.json`);
//! - [`print`]: the table `hil run` prints.

mod peers;
mod print;
mod start;
mod summary;

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use bridge::Namespace;
use bridge::service::Domain;
use bridge::summary::{ControllerSummary, PlantSummary};
use bridge_runtime::cli::viz::LiveArgs;
use bridge_runtime::files::read_json;
use controller::cli::ModeArgs;
use controller::realtime::OnPlantEnd;

use crate::cmd::relay::RelayRole;
use crate::launch::Proc;

pub use print::print;
use start::start_relays;
pub use start::{IP, controller_env};
pub(crate) use start::{start_controller, start_plant, start_viz};
use summary::relay_imbalances;
pub use summary::{RunSummary, SummaryJson, relay_imbalances_of};

/// Which controller a run drives.
#[derive(Debug, Clone)]
pub enum ControllerSpec {
    /// Ours (`controller run`) in this mode, on this CPU if one is given.
    Ours {
        /// Its mode and numbers.
        mode: ModeArgs,
        /// The CPU to pin it to.
        cpu: Option<usize>,
    },
    /// A user's command line, run as `sh -c 'exec CMD'` with the run's namespace, domain, wait
    /// mode, end-of-run policy, summary path, run folder, tick rate and excitation frequency in
    /// its environment ([`controller_env`]).
    Command(String),
    /// A co-simulation FMU as the law in our runner (`controller run --fmu`), on this CPU if
    /// one is given.
    Fmu {
        /// The FMU.
        fmu: PathBuf,
        /// Its map file and parameters.
        options: controller::cli::FmuOptions,
        /// The CPU to pin its runner to.
        cpu: Option<usize>,
    },
}

impl ControllerSpec {
    /// Ours in `mode`, on no CPU of its own.
    pub fn ours(mode: &controller::Mode) -> Self {
        Self::Ours { mode: ModeArgs::from_mode(mode), cpu: None }
    }

    /// The CPU our runner is pinned to (a user's program pins itself).
    pub fn cpu(&self) -> Option<usize> {
        match self {
            Self::Ours { cpu, .. } | Self::Fmu { cpu, .. } => *cpu,
            Self::Command(_) => None,
        }
    }
}

/// The processes of one run, each with its own typed arguments: the plant's flags as `plant run`
/// takes them, the controller, viz, and the relays of a relayed run. Every front door gets one
/// from [`crate::spec::RunSpec::prepare`].
#[derive(Debug, Clone)]
pub struct Launch {
    /// Run folder.
    pub dir: PathBuf,
    /// The plant's flags: its namespace (the run's), wait mode (both processes'), rate,
    /// duration, excitation, lock-step, parameters and faults. The run fills in its domain, its
    /// summary and output folder, and a start timeout.
    pub plant: plant::cli::RunArgs,
    /// The controller under test.
    pub controller: ControllerSpec,
    /// Start `viz` as a third process with these flags (its sink, priority, CPU); the run fills
    /// in its namespace, domain, summary and `--exit-on-end`. It subscribes before the plant
    /// starts.
    pub viz: Option<LiveArgs>,
    /// Put the controller in a domain of its own, joined to the plant's by two relays.
    pub relay: Option<RelayLink>,
    /// What `--wait auto` chose for the plant's (and the controller's) wait mode, if it was asked.
    pub wait_choice: Option<crate::spec::WaitChoice>,
}

impl Launch {
    /// The run's namespace.
    pub fn namespace(&self) -> &Namespace {
        &self.plant.loop_args.namespace
    }
}

/// A relayed run: the controller in its own domain, as on another host, joined to the plant's
/// (hil's) by two `hil relay` processes over Zenoh.
#[derive(Debug, Clone)]
pub struct RelayLink {
    /// The controller's domain.
    pub controller_domain: Domain,
    /// The Zenoh endpoint the plant's relay listens on and the controller's connects to.
    pub endpoint: String,
    /// The link's lease, ms (`hil relay --lease-ms`).
    pub lease_ms: u64,
    /// Run the controller's relay in this network namespace (`ip netns exec`): the link then
    /// crosses a veth pair that can be cut, as between two hosts.
    pub controller_netns: Option<String>,
}

/// Starts both processes, waits for the run, collects and joins their summaries.
pub fn run(spec: &Launch) -> Result<RunSummary> {
    start(spec)?.finish()
}

/// A run whose processes are going, by role.
pub struct Running<'a> {
    spec: &'a Launch,
    /// The preflight's checks (none in lock-step, which keeps no time).
    preflight: Option<Vec<crate::doctor::Check>>,
    /// viz, when the launch has it.
    pub viz: Option<Proc>,
    /// The relays of a relayed run: the plant's, then the controller's.
    pub relays: Vec<Proc>,
    /// The controller.
    pub controller: Proc,
    /// The plant.
    pub plant: Proc,
}

/// Starts viz (if asked), the controller and the plant; [`Running::finish`] collects them.
pub fn start(spec: &Launch) -> Result<Running<'_>> {
    start_with(spec, OnPlantEnd::Exit)
}

/// [`start`], the controller doing `on_plant_end` at each plant's end of run (`wait`: a run
/// whose plant is restarted, as `hil chaos` does).
pub fn start_with(spec: &Launch, on_plant_end: OnPlantEnd) -> Result<Running<'_>> {
    start_hooked(spec, on_plant_end, &mut || Ok(()))
}

/// [`start`], with `before_plant` done once the controller started and before the plant does
/// (a lock-step scenario's changes sent for their ticks).
pub fn start_then<'a>(spec: &'a Launch, before_plant: &mut dyn FnMut() -> Result<()>) -> Result<Running<'a>> {
    start_hooked(spec, OnPlantEnd::Exit, before_plant)
}

fn start_hooked<'a>(
    spec: &'a Launch,
    on_plant_end: OnPlantEnd,
    before_plant: &mut dyn FnMut() -> Result<()>,
) -> Result<Running<'a>> {
    std::fs::create_dir_all(&spec.dir).with_context(|| format!("creating {}", spec.dir.display()))?;
    let p = &spec.plant;
    let spinning = if p.loop_args.wait == bridge::pacing::WaitMode::Spin { 2 } else { 0 };
    if let Some(c) = &spec.wait_choice {
        // Lock-step has no deadlines to wait for: the mode is how each side waits for the other.
        let what = if p.lockstep { " for the lock-step hand-offs" } else { "" };
        println!("wait: auto chose {}{what}: {}", c.chosen, c.reason);
    }
    let preflight = (!p.lockstep).then(|| crate::doctor::preflight(&p.loop_args.namespace, p.rate_hz, spinning));
    // viz first, so that it sees the run from its first sample; nobody waits for it after that.
    let viz = start_viz(spec)?;
    let relays = start_relays(spec, on_plant_end)?;
    let mut controller = start_controller(spec, on_plant_end)?;
    if let Err(e) = before_plant() {
        let _ = controller.stop(Duration::from_secs(2));
        return Err(e);
    }
    let plant = start_plant(spec)?;
    Ok(Running { spec, preflight, viz, relays, controller, plant })
}

/// Waits for the plant's run, at most `budget`; on SIGINT or SIGTERM to hil it stops the plant,
/// which ends its run cleanly (the controller and viz follow its end-of-run marker). A peer
/// (named) that exits before the run began stops the plant and is the error.
fn wait_for_plant(
    plant: &mut Proc,
    budget: Duration,
    peers: &mut [(String, &mut Proc)],
    began: &mut peers::Began,
) -> Result<std::process::ExitStatus> {
    let start = std::time::Instant::now();
    let mut told = false;
    loop {
        if let Some(status) = plant.try_wait()? {
            return Ok(status);
        }
        if !began.now() {
            for (who, p) in peers.iter_mut() {
                if let Some(status) = p.try_wait()? {
                    plant.stop(Duration::from_secs(2))?;
                    return Err(peers::gone_before_start(who, p, status));
                }
            }
        }
        if bridge::signal::termination_requested() && !told {
            plant.terminate();
            told = true;
        }
        if start.elapsed() > budget {
            return plant.stop(Duration::from_secs(2));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Removes what the run's dead nodes left in shared memory (a process killed, by a fault, a test
/// or the kernel, leaves its node's files), as their domain's next node would: the namespace's
/// in hil's domain, and a relayed run's controller domain (made for the run) whole. Nothing
/// depends on it: a file it cannot remove is one `hil doctor` names.
pub fn remove_what_the_dead_left(ns: &Namespace, run_domain: Option<&Domain>) {
    let _ = bridge_runtime::registry::remove_dead_nodes(ns);
    if let Some(d) = run_domain {
        let _ = bridge_runtime::machine::remove_domain(d);
    }
}

/// Waits for `p` up to `timeout`, then stops it (SIGTERM, SIGKILL after `grace`).
fn wait_or_stop(p: &mut Proc, timeout: Duration, grace: Duration) -> Result<std::process::ExitStatus> {
    match p.wait_timeout(timeout)? {
        Some(s) => Ok(s),
        None => p.stop(grace),
    }
}

impl Running<'_> {
    /// A new plant of `launch` (its folder, its run time) in place of the one that ended.
    pub fn restart_plant(&mut self, launch: &Launch) -> Result<()> {
        std::fs::create_dir_all(&launch.dir).with_context(|| format!("creating {}", launch.dir.display()))?;
        self.plant = start_plant(launch)?;
        Ok(())
    }

    /// A new controller of `launch` in place of the one that ended.
    pub fn restart_controller(&mut self, launch: &Launch, on_plant_end: OnPlantEnd) -> Result<()> {
        std::fs::create_dir_all(&launch.dir).with_context(|| format!("creating {}", launch.dir.display()))?;
        self.controller = start_controller(launch, on_plant_end)?;
        Ok(())
    }

    /// A new relay of `role` in place of the one that ended (the run's endpoint and lab), its
    /// summary and log in `dir`.
    pub fn restart_relay(&mut self, role: RelayRole, on_plant_end: OnPlantEnd, dir: &std::path::Path) -> Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let relay = start::start_relay(self.spec, role, on_plant_end, dir)?;
        match self.relay_mut(role) {
            Some(slot) => *slot = relay,
            None => bail!("a run without relays has no relay to restart"),
        }
        Ok(())
    }

    /// The relay of `role` (none in a run without relays).
    pub fn relay_mut(&mut self, role: RelayRole) -> Option<&mut Proc> {
        self.relays.get_mut(usize::from(role == RelayRole::Controller))
    }

    /// The launch this run was started from.
    pub fn launch(&self) -> &Launch {
        self.spec
    }

    /// Whether the plant is still running.
    pub fn plant_running(&mut self) -> bool {
        matches!(self.plant.child.try_wait(), Ok(None))
    }

    /// Waits for the run to end, collects and joins the summaries.
    pub fn finish(self) -> Result<RunSummary> {
        self.finish_as(false)
    }

    /// [`Running::finish`] of a run whose controller was replaced mid-run: no one controller
    /// saw the whole run, so the accounting is the plant's own and no controller summary is
    /// joined (each controller's is in its own folder).
    pub fn finish_replaced(self) -> Result<RunSummary> {
        self.finish_as(true)
    }

    fn finish_as(self, replaced: bool) -> Result<RunSummary> {
        let Running { spec, preflight, mut viz, mut relays, mut controller, mut plant } = self;
        let (plant_pid, controller_pid) = (plant.pid(), controller.pid());
        let budget = Duration::from_secs_f64(spec.plant.duration_s + 40.0);
        let mut began = peers::Began::new(spec.dir.join("plant.log"));
        let who = match spec.controller {
            ControllerSpec::Ours { .. } => "the controller",
            ControllerSpec::Fmu { .. } => "the FMU under test",
            ControllerSpec::Command(_) => "the controller under test",
        };
        let mut peers: Vec<(String, &mut Proc)> = vec![(who.to_string(), &mut controller)];
        peers.extend(relays.iter_mut().map(|r| (format!("the {}", r.name), r)));
        let plant_status = wait_for_plant(&mut plant, budget, &mut peers, &mut began)?;
        let controller_status = wait_or_stop(&mut controller, Duration::from_secs(5), Duration::from_secs(2))?;
        for r in &mut relays {
            let status = wait_or_stop(r, Duration::from_secs(5), Duration::from_secs(2))?;
            if !status.success() {
                bail!("the {} failed ({status}); see its log in {}", r.name, spec.dir.display());
            }
        }
        let viz_status = match &mut viz {
            Some(v) => Some(wait_or_stop(v, Duration::from_secs(30), Duration::from_secs(10))?),
            None => None,
        };
        remove_what_the_dead_left(spec.namespace(), spec.relay.as_ref().map(|l| &l.controller_domain));
        if let ControllerSpec::Fmu { .. } = spec.controller {
            controller::fmu::unpack::remove_left_in(&spec.dir);
        }
        let log = |name: &str| spec.dir.join(format!("{name}.log")).display().to_string();
        // Nobody waits for viz, so nobody fails for it: what it did goes into the summary.
        let viz_error = viz_status.filter(|s| !s.success()).map(|s| format!("viz failed ({s}); see {}", log("viz")));
        if !plant_status.success() {
            bail!("the plant failed {}", peers::failed(&plant, plant_status, &log("plant")));
        }
        if !controller_status.success() {
            bail!("{who} failed {}", peers::failed(&controller, controller_status, &log("controller")));
        }
        let p: PlantSummary = read_json(&spec.dir.join("plant.json"))?;
        let c: Option<ControllerSummary> = match &spec.controller {
            _ if replaced => None,
            ControllerSpec::Ours { .. } | ControllerSpec::Fmu { .. } => {
                Some(read_json(&spec.dir.join("controller.json"))?)
            }
            ControllerSpec::Command(_) => read_json(&spec.dir.join("controller.json")).ok(),
        };
        let viz = match (&spec.viz, &viz_error) {
            (Some(_), None) => Some(read_json(&spec.dir.join("viz.json"))?),
            _ => None,
        };
        let mut summary = RunSummary::of(spec, p, c, viz, plant_pid, controller_pid);
        (summary.viz_error, summary.preflight, summary.wait_choice) = (viz_error, preflight, spec.wait_choice.clone());
        if spec.relay.is_some() {
            for role in [RelayRole::Plant, RelayRole::Controller] {
                summary.relays.push(read_json(&spec.dir.join(format!("{}.json", role.file_stem())))?);
            }
            summary.relay_imbalances = relay_imbalances(&summary);
            summary.accounting.accounted &= summary.relay_imbalances.is_empty();
        }
        Ok(summary)
    }
}
