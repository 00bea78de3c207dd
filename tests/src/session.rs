//! One run of the loop's processes (what `hil run` and every experiment and stress trial do):
//! plant and controller as separate OS processes, viz beside them if asked, their summaries
//! collected into one.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use bridge::Namespace;
use bridge::cli::viz::LiveArgs;
use bridge::files::read_json;
use bridge::latency::Percentiles;
use bridge::pacing::WaitMode;
use bridge::service::Domain;
use bridge::summary::{
    Accounting, ControllerSummary, ForceSummary, PlantLatency, PlantSummary, RelaySummary, VizSummary,
};
use clap::ValueEnum;
use controller::cli::ModeArgs;
use controller::realtime::OnPlantEnd;
use serde::Serialize;

use crate::cli::{self, RelayArgs, RelayRole};
use crate::launch::{self, Proc};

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
}

impl ControllerSpec {
    /// Ours in `mode`, on no CPU of its own.
    pub fn ours(mode: &controller::Mode) -> Self {
        Self::Ours { mode: ModeArgs::from_mode(mode), cpu: None }
    }
}

/// The processes of one run, each with its own typed arguments: the plant's flags as `plant
/// run` takes them, the controller, viz, and the relays of a relayed run (a [`crate::spec::RunSpec`]
/// prepared, or an experiment's, a sweep's or a trial's run).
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
}

impl Launch {
    /// A run in `namespace` and `dir` of `controller` against the plant's defaults (10 kHz, the
    /// paper's 20 Hz, 0.18 mm), no viz, no relay.
    pub fn new(namespace: &str, dir: PathBuf, controller: ControllerSpec) -> Result<Self> {
        let mut plant = plant::cli::RunArgs::defaults()?;
        plant.loop_args.namespace = Namespace::new(namespace)?;
        plant.loop_args.wait = WaitMode::Spin;
        Ok(Self { dir, plant, controller, viz: None, relay: None })
    }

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
}

/// The run's summary (`summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Run folder.
    pub dir: String,
    /// Namespace.
    pub namespace: String,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Lock-step (waits for every command) or real time.
    pub lockstep: bool,
    /// Wait mode.
    pub wait: String,
    /// Wall time of the plant's loop, s.
    pub duration_s: f64,
    /// Ticks.
    pub cycles: u64,
    /// Ticks whose command was not there in time.
    pub deadline_misses: u64,
    /// deadline_misses / cycles.
    pub miss_rate: f64,
    /// Stalls of the plant's process (it woke more than ten periods late and moved on).
    pub stalls: u64,
    /// The tick slots the stalls skipped (not in `cycles`, not in `deadline_misses`).
    pub stalled_ticks: u64,
    /// Commands that came after their deadline.
    pub late_commands: u64,
    /// Samples and commands lost in transport.
    pub lost_samples: u64,
    /// Commands the plant refused.
    pub rejected_commands: u64,
    /// Ticks in safe state.
    pub safe_state_ticks: u64,
    /// Times the loop was broken (controller silent long enough for the safe torque).
    pub outages: u64,
    /// Time the loop was broken in all, s.
    pub broken_s: f64,
    /// Lock-step: steps per second across the processes.
    pub lockstep_steps_per_s: Option<f64>,
    /// Lock-step: whether the channels are bit-identical to the same code in one process.
    pub lockstep_identical: Option<bool>,
    /// Plant process id.
    pub plant_pid: u32,
    /// Controller process id.
    pub controller_pid: u32,
    /// The user's controller command, when the run drove one (`--controller-cmd`).
    pub controller_cmd: Option<String>,
    /// The counts of both sides.
    pub accounting: Accounting,
    /// Latency percentiles, ns.
    pub latency_ns: PlantLatency,
    /// Controller compute time as the controller measured it, ns.
    pub controller_compute_ns: Percentiles,
    /// The transmitted force.
    pub force: Option<ForceSummary>,
    /// What viz received, when it ran.
    pub viz: Option<VizSummary>,
    /// What became of viz when it did not end cleanly (the run does not fail for it).
    pub viz_error: Option<String>,
    /// The plant's whole summary.
    pub plant: PlantSummary,
    /// The controller's whole summary (none when a user's controller wrote none: then only the
    /// plant's own counts are checked).
    pub controller: Option<ControllerSummary>,
    /// A relayed run's relays (the plant's, then the controller's); empty otherwise.
    pub relays: Vec<RelaySummary>,
    /// What does not add up across the relays (part of `accounting.accounted`).
    pub relay_imbalances: Vec<String>,
    /// The spec the run ran (`hil run`; `hil run --spec` reads it back from its TOML form).
    pub spec: Option<crate::spec::RunSpec>,
}

/// Starts both processes, waits for the run, collects and joins their summaries.
pub fn run(spec: &Launch) -> Result<RunSummary> {
    start(spec)?.finish()
}

/// A run whose processes are going.
pub struct Running<'a> {
    spec: &'a Launch,
    viz: Option<Proc>,
    /// The relays of a relayed run: the plant's, then the controller's.
    relays: Vec<Proc>,
    controller: Proc,
    plant: Proc,
}

/// Starts viz (if asked), the controller and the plant; [`Running::finish`] collects them.
pub fn start(spec: &Launch) -> Result<Running<'_>> {
    std::fs::create_dir_all(&spec.dir).with_context(|| format!("creating {}", spec.dir.display()))?;
    // viz first, so that it sees the run from its first sample; nobody waits for it after that.
    let viz = start_viz(spec)?;
    let relays = start_relays(spec)?;
    let controller = start_controller(spec, OnPlantEnd::Exit)?;
    let plant = start_plant(spec)?;
    Ok(Running { spec, viz, relays, controller, plant })
}

/// The two relays of a relayed run (none otherwise), each exiting after the run's end.
fn start_relays(spec: &Launch) -> Result<Vec<Proc>> {
    let Some(link) = &spec.relay else { return Ok(Vec::new()) };
    let hil = launch::binary("hil")?;
    let mut relays = Vec::new();
    for (role, domain) in
        [(RelayRole::Plant, bridge::service::domain().clone()), (RelayRole::Controller, link.controller_domain.clone())]
    {
        let side = if role == RelayRole::Plant { "plant" } else { "controller" };
        let (listen, connect) = match role {
            RelayRole::Plant => (Some(link.endpoint.clone()), None),
            RelayRole::Controller => (None, Some(link.endpoint.clone())),
        };
        let args = RelayArgs {
            namespace: spec.namespace().clone(),
            listen,
            connect,
            role: Some(role),
            summary: Some(spec.dir.join(format!("relay_{side}.json"))),
            on_plant_end: OnPlantEnd::Exit,
        };
        let env = [(bridge::env::DOMAIN, domain.as_str().to_string())];
        let log = spec.dir.join(format!("relay_{side}.log"));
        relays.push(Proc::spawn_env(
            &format!("{side}'s relay"),
            &hil,
            &cli::self_args(cli::RELAY, &args)?,
            &env,
            &log,
        )?);
    }
    Ok(relays)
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

/// Ours with its flags, or the user's command with the run's environment.
pub(crate) fn start_controller(spec: &Launch, on_plant_end: OnPlantEnd) -> Result<Proc> {
    let summary = spec.dir.join("controller.json");
    let log = spec.dir.join("controller.log");
    match &spec.controller {
        ControllerSpec::Ours { mode, cpu } => {
            let mut a = controller::cli::RunArgs::defaults()?;
            a.mode = mode.clone();
            let l = &mut a.runner.loop_args;
            (l.namespace, l.wait, l.cpu) = (spec.namespace().clone(), spec.plant.loop_args.wait, *cpu);
            l.domain.domain = controller_domain(spec);
            a.runner.on_plant_end = on_plant_end;
            (a.runner.summary, a.runner.out) = (Some(summary), Some(spec.dir.clone()));
            Proc::spawn("controller", &launch::binary("controller")?, &a.to_args()?, &log)
        }
        ControllerSpec::Command(cmd) => {
            // A summary left by an earlier run in this folder must not pass for this one's.
            let _ = std::fs::remove_file(&summary);
            Proc::spawn_shell("controller", cmd, &controller_env(spec, on_plant_end), &log)
        }
    }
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
        excitation_hz: spec.plant.freq_hz,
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
    let p = Proc::spawn("viz", &launch::binary("viz")?, &a.to_args()?, &spec.dir.join("viz.log"))?;
    // Subscribed, not only started: a viz starved by a busy machine could otherwise subscribe
    // after the whole run.
    let since = std::time::Instant::now();
    while probe.sensor_subscribers()? <= before {
        if since.elapsed() > Duration::from_secs(30) {
            bail!("viz did not subscribe within 30 s; see {}", spec.dir.join("viz.log").display());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(Some(p))
}

/// Waits for the plant's run, at most `budget`; on SIGINT or SIGTERM to hil it stops the plant,
/// which ends its run cleanly (the controller and viz follow its end-of-run marker).
fn wait_for_plant(plant: &mut Proc, budget: Duration) -> Result<std::process::ExitStatus> {
    let start = std::time::Instant::now();
    let mut told = false;
    loop {
        if let Some(status) = plant.try_wait()? {
            return Ok(status);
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

/// Waits for `p` up to `timeout`, then stops it (SIGTERM, SIGKILL after `grace`).
fn wait_or_stop(p: &mut Proc, timeout: Duration, grace: Duration) -> Result<std::process::ExitStatus> {
    match p.wait_timeout(timeout)? {
        Some(s) => Ok(s),
        None => p.stop(grace),
    }
}

impl Running<'_> {
    /// Whether the plant is still running.
    pub fn plant_running(&mut self) -> bool {
        matches!(self.plant.child.try_wait(), Ok(None))
    }

    /// Waits for the run to end, collects and joins the summaries.
    pub fn finish(self) -> Result<RunSummary> {
        let Running { spec, mut viz, mut relays, mut controller, mut plant } = self;
        let (plant_pid, controller_pid) = (plant.pid(), controller.pid());
        let plant_status = wait_for_plant(&mut plant, Duration::from_secs_f64(spec.plant.duration_s + 40.0))?;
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
        let log = |name: &str| spec.dir.join(format!("{name}.log")).display().to_string();
        // Nobody waits for viz, so nobody fails for it: what it did goes into the summary.
        let viz_error = viz_status.filter(|s| !s.success()).map(|s| format!("viz failed ({s}); see {}", log("viz")));
        if !plant_status.success() {
            bail!("the plant failed ({plant_status}); see {}", log("plant"));
        }
        if !controller_status.success() {
            bail!("the controller failed ({controller_status}); see {}", log("controller"));
        }
        let p: PlantSummary = read_json(&spec.dir.join("plant.json"))?;
        let c: Option<ControllerSummary> = match &spec.controller {
            ControllerSpec::Ours { .. } => Some(read_json(&spec.dir.join("controller.json"))?),
            ControllerSpec::Command(_) => read_json(&spec.dir.join("controller.json")).ok(),
        };
        let viz = match (&spec.viz, &viz_error) {
            (Some(_), None) => Some(read_json(&spec.dir.join("viz.json"))?),
            _ => None,
        };
        let mut summary = RunSummary::of(spec, p, c, viz, plant_pid, controller_pid);
        summary.viz_error = viz_error;
        if spec.relay.is_some() {
            for side in ["plant", "controller"] {
                summary.relays.push(read_json(&spec.dir.join(format!("relay_{side}.json")))?);
            }
            summary.relay_imbalances = relay_imbalances(&summary);
            summary.accounting.accounted &= summary.relay_imbalances.is_empty();
        }
        Ok(summary)
    }
}

impl RunSummary {
    fn of(
        spec: &Launch,
        p: PlantSummary,
        c: Option<ControllerSummary>,
        viz: Option<VizSummary>,
        plant_pid: u32,
        controller_pid: u32,
    ) -> Self {
        let accounting = match &c {
            Some(c) => Accounting::of(&p, c),
            None => Accounting::plant_only(&p),
        };
        Self {
            dir: spec.dir.display().to_string(),
            namespace: spec.namespace().to_string(),
            rate_hz: p.rate_hz,
            lockstep: p.lockstep,
            wait: p.wait.clone(),
            duration_s: p.duration_s,
            cycles: p.cycles,
            deadline_misses: p.deadline_misses,
            miss_rate: if p.cycles > 0 { p.deadline_misses as f64 / p.cycles as f64 } else { 0.0 },
            stalls: p.stalls,
            stalled_ticks: p.stalled_ticks,
            late_commands: p.late_commands,
            lost_samples: accounting.samples_lost + p.lost_commands,
            rejected_commands: p.rejected_commands,
            safe_state_ticks: p.safe_state_ticks,
            outages: p.outages,
            broken_s: p.broken_s,
            lockstep_steps_per_s: p.lockstep_steps_per_s,
            lockstep_identical: None,
            plant_pid,
            controller_pid,
            controller_cmd: match &spec.controller {
                ControllerSpec::Ours { .. } => None,
                ControllerSpec::Command(cmd) => Some(cmd.clone()),
            },
            accounting,
            latency_ns: p.latency_ns.clone(),
            controller_compute_ns: c.as_ref().map(|c| c.latency_ns.compute).unwrap_or_default(),
            force: p.force.clone(),
            viz,
            viz_error: None,
            plant: p,
            controller: c,
            relays: Vec::new(),
            relay_imbalances: Vec::new(),
            spec: None,
        }
    }
}

/// The identities across the relays of a run: each direction of each relay forwards or counts
/// what it took; the link delivers what was put on it; the plant's relay took every sample the
/// plant sent (and its end-of-run marker), the controller's every command the controller sent.
fn relay_imbalances(s: &RunSummary) -> Vec<String> {
    let [rp, rc] = s.relays.as_slice() else { return vec!["a relayed run needs two relay summaries".into()] };
    let mut out = Vec::new();
    for (name, r) in [("plant's", rp), ("controller's", rc)] {
        for (way, d) in [("outbound", &r.outbound), ("inbound", &r.inbound)] {
            if !d.balanced() {
                out.push(format!("the {name} relay's {way} messages do not add up: {d:?}"));
            }
        }
    }
    let mut check = |what: &str, left: u64, right: u64| {
        if left != right {
            out.push(format!("{what}: {left} against {right}"));
        }
    };
    check("samples put on the link / arrived", rp.outbound.forwarded, rc.inbound.received);
    check("commands put on the link / arrived", rc.outbound.forwarded, rp.inbound.received);
    let marker = u64::from(s.plant.cycles > 0);
    let taken = |d: &bridge::summary::RelayDirection| d.received - d.handshakes + d.gaps;
    check(
        "samples the plant sent (and its marker) / the plant's relay took",
        s.plant.samples_sent + marker,
        taken(&rp.outbound),
    );
    if let Some(c) = &s.controller {
        check("commands the controller sent / the controller's relay took", c.commands_sent, taken(&rc.outbound));
    }
    out
}

fn us(ns: u64) -> f64 {
    ns as f64 * 1e-3
}

/// The short table `hil run` prints.
pub fn print(s: &RunSummary) {
    println!(
        "run {} (namespace {}, plant pid {}, controller pid {})",
        s.dir, s.namespace, s.plant_pid, s.controller_pid
    );
    println!(
        "  {} Hz, {}{}, {:.2} s: {} cycles, {} deadline misses ({:.3} %), {} late, {} lost, {} rejected, {} in safe state",
        s.rate_hz,
        s.wait,
        if s.lockstep { ", lock-step" } else { "" },
        s.duration_s,
        s.cycles,
        s.deadline_misses,
        100.0 * s.miss_rate,
        s.late_commands,
        s.lost_samples,
        s.rejected_commands,
        s.safe_state_ticks
    );
    let a = &s.accounting;
    if s.stalls > 0 {
        println!(
            "  the plant stalled {} times ({} tick slots skipped, {:.3} s): its process was stopped or not run",
            s.stalls, s.stalled_ticks, s.plant.stall_s
        );
    }
    if let Some(cmd) = &s.controller_cmd {
        println!("  controller under test: `{cmd}`");
    }
    if s.controller.is_none() {
        println!(
            "  accounting: the controller wrote no summary: only the plant's counts are checked ({} ticks, {} commands received, {} lost): {}",
            s.cycles,
            a.commands_received,
            a.commands_lost,
            if a.accounted { "they add up" } else { "NOT ACCOUNTED" }
        );
    } else {
        print_accounting(a);
    }
    if let Some(f) = &s.plant.faults {
        for line in f.lines(&s.latency_ns.injected_delay) {
            println!("  {line}");
        }
    }
    print_latency(&s.latency_ns);
    print_relays(s);
    if let Some(e) = &s.viz_error {
        println!("  {e}: the loop did not wait for it and is unaffected");
    }
    if let Some(v) = &s.viz {
        println!(
            "  viz: {} samples received, {} lost, {} before joining, {} folded into {} display rows",
            v.samples_received, v.samples_lost, v.samples_before_join, v.samples_decimated, v.rows_logged
        );
    }
    print_outcome(s);
}

/// The lock-step check, the broken loop, the misses and the force.
fn print_outcome(s: &RunSummary) {
    if let Some(r) = s.lockstep_steps_per_s {
        let same = match s.lockstep_identical {
            Some(true) => "bit-identical to the same code in one process",
            Some(false) => "NOT bit-identical to the same code in one process",
            None => "not compared (the controller under test is not our code: nothing to run in one process)",
        };
        println!("  lock-step: {r:.0} steps/s across the processes; channels {same}");
    }
    if s.outages > 0 {
        println!("  loop broken {} times, {:.3} s in all", s.outages, s.broken_s);
    }
    if s.deadline_misses > 0 && !s.lockstep {
        println!(
            "  deadline misses are the host's timing as much as the loop's: compare {} with this machine's in tests/MEASUREMENTS.md (\"Wait modes\") or measure it beside bare iceoryx2 with `hil stress --baseline`",
            s.wait
        );
    }
    if let Some(f) = &s.force {
        println!(
            "  transmitted force over {:.1} s at {} Hz: {:.1} N RMS; as the paper's apparent stiffness (force / X): {:.2} kN/mm RMS, {:.3} kN/mm fundamental; spring alone {:.1} kN/mm: reduction x{:.2} RMS, x{:.0} fundamental",
            f.measured_s,
            f.freq_hz,
            f.net.net_force_rms_n,
            f.net.apparent_stiffness_rms_kn_per_mm,
            f.net.apparent_stiffness_fundamental_kn_per_mm,
            f.net.spring_stiffness_kn_per_mm,
            f.net.rms_reduction,
            f.net.fundamental_reduction
        );
    }
}

/// The latency table of a run, µs.
fn print_latency(l: &PlantLatency) {
    println!("  latency, µs         p50      p99    p99.9   p99.99      max    count");
    for (name, p) in [
        ("round trip", &l.round_trip),
        ("sensor leg", &l.sensor_leg),
        ("command leg", &l.command_leg),
        ("controller", &l.controller_compute),
        ("plant step", &l.step),
        ("wake lateness", &l.wake_lateness),
    ] {
        println!(
            "  {name:<15} {:8.2} {:8.2} {:8.2} {:8.2} {:8.2} {:8}",
            us(p.p50),
            us(p.p99),
            us(p.p999),
            us(p.p9999),
            us(p.max),
            p.count
        );
    }
}

/// What carried the loop; a relayed run's relays: what each carried, and whether it adds up
/// across them.
fn print_relays(s: &RunSummary) {
    if !s.plant.transport.is_empty() {
        println!("  carried by {}", s.plant.transport);
    }
    if s.plant.legs_left_out > 0 {
        println!(
            "  one-way legs left out for {} answers: the controller's stamps are not on the plant's clock (the round trip counts every answer)",
            s.plant.legs_left_out
        );
    }
    for r in &s.relays {
        println!(
            "  {} relay ({}, domain {}): out {} of {} forwarded, in {} of {} ({} before its peer was there); residence p50 {:.1} µs, p99 {:.1} µs",
            r.side,
            r.endpoint,
            if r.domain.is_empty() { "(default)" } else { &r.domain },
            r.outbound.forwarded,
            r.outbound.received,
            r.inbound.forwarded,
            r.inbound.received,
            r.inbound.dropped_no_peer,
            us(r.residence_ns.p50),
            us(r.residence_ns.p99)
        );
    }
    if !s.relays.is_empty() {
        match s.relay_imbalances.as_slice() {
            [] => println!("  across the relays: every sample and command accounted"),
            list => list.iter().for_each(|l| println!("  across the relays: NOT ACCOUNTED: {l}")),
        }
    }
}

/// Both sides' counts, and whether they add up.
fn print_accounting(a: &Accounting) {
    println!(
        "  accounting: samples {} sent = {} received + {} lost + {} before join; {} skipped by the controller (a newer one was waiting: it answers the newest); commands {} sent = {} received + {} lost: {}",
        a.samples_sent,
        a.samples_received,
        a.samples_lost,
        a.samples_before_join,
        a.samples_skipped,
        a.commands_sent,
        a.commands_received,
        a.commands_lost,
        if a.accounted { "all accounted" } else { "NOT ACCOUNTED" }
    );
}
