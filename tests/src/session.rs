//! One run of the loop's processes (what `hil run` and every experiment and stress trial do):
//! plant and controller as separate OS processes, viz beside them if asked, their summaries
//! collected into one.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use bridge::files::read_json;
use bridge::latency::Percentiles;
use bridge::pacing::WaitMode;
use bridge::summary::{Accounting, ControllerSummary, ForceSummary, PlantLatency, PlantSummary, VizSummary};
use serde::Serialize;

use crate::launch::{self, Proc};

/// What `hil run` runs.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Namespace of the run's services.
    pub namespace: String,
    /// Run folder.
    pub dir: PathBuf,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Plant run time, s.
    pub duration_s: f64,
    /// Wait mode of both processes.
    pub wait: WaitMode,
    /// Excitation frequency, Hz.
    pub freq_hz: f64,
    /// Excitation amplitude, mm.
    pub amplitude_mm: f64,
    /// The controller's arguments after `controller run` (mode and its numbers).
    pub controller_args: Vec<String>,
    /// Extra arguments of `plant run`.
    pub plant_args: Vec<String>,
    /// Start `viz` as a third process with these sink arguments (it subscribes before the
    /// plant starts and exits at the end of the run).
    pub viz_args: Option<Vec<String>>,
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
    /// The plant's whole summary.
    pub plant: PlantSummary,
    /// The controller's whole summary.
    pub controller: ControllerSummary,
}

/// The `controller run` arguments that select `mode`.
pub fn controller_args(mode: &controller::Mode) -> Vec<String> {
    controller::cli::ModeArgs::from_mode(mode).to_args()
}

/// Starts both processes, waits for the run, collects and joins their summaries.
pub fn run(spec: &RunSpec) -> Result<RunSummary> {
    start(spec)?.finish()
}

/// A run whose processes are going.
pub struct Running<'a> {
    spec: &'a RunSpec,
    viz: Option<Proc>,
    controller: Proc,
    plant: Proc,
}

/// Starts viz (if asked), the controller and the plant; [`Running::finish`] collects them.
pub fn start(spec: &RunSpec) -> Result<Running<'_>> {
    std::fs::create_dir_all(&spec.dir).with_context(|| format!("creating {}", spec.dir.display()))?;
    let dir = spec.dir.display().to_string();
    let plant_json = spec.dir.join("plant.json");
    let controller_json = spec.dir.join("controller.json");
    let wait = spec.wait.to_string();
    let mut controller_args: Vec<String> =
        ["run", "--namespace", &spec.namespace, "--wait", &wait].iter().map(|s| s.to_string()).collect();
    controller_args.extend(spec.controller_args.iter().cloned());
    controller_args.extend(
        ["--on-plant-end", "exit", "--summary", &controller_json.display().to_string(), "--out", &dir]
            .iter()
            .map(|s| s.to_string()),
    );
    let mut plant_args: Vec<String> = vec![
        "run".into(),
        "--namespace".into(),
        spec.namespace.clone(),
        "--wait".into(),
        wait.clone(),
        "--rate-hz".into(),
        spec.rate_hz.to_string(),
        "--duration-s".into(),
        spec.duration_s.to_string(),
        "--freq-hz".into(),
        spec.freq_hz.to_string(),
        "--amplitude-mm".into(),
        spec.amplitude_mm.to_string(),
        "--start-timeout-s".into(),
        "30".into(),
        "--summary".into(),
        plant_json.display().to_string(),
        "--out".into(),
        dir.clone(),
    ];
    plant_args.extend(spec.plant_args.iter().cloned());

    // viz first, so that it sees the run from its first sample; nobody waits for it after that.
    let viz_json = spec.dir.join("viz.json");
    let viz = match &spec.viz_args {
        Some(sink) => {
            let mut args: Vec<String> =
                ["--namespace", &spec.namespace, "--exit-on-end", "--summary", &viz_json.display().to_string()]
                    .iter()
                    .map(|s| s.to_string())
                    .collect();
            args.extend(sink.iter().cloned());
            let p = Proc::spawn("viz", &launch::binary("viz")?, &args, &spec.dir.join("viz.log"))?;
            // Subscribed, not only started: a viz starved by a busy machine could otherwise
            // subscribe after the whole run.
            let probe = bridge::service::SubscriberProbe::new(&bridge::Namespace::new(&spec.namespace)?)?;
            let since = std::time::Instant::now();
            while probe.sensor_subscribers()? == 0 {
                if since.elapsed() > Duration::from_secs(30) {
                    bail!("viz did not subscribe within 30 s; see {}", spec.dir.join("viz.log").display());
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            Some(p)
        }
        None => None,
    };
    let controller =
        Proc::spawn("controller", &launch::binary("controller")?, &controller_args, &spec.dir.join("controller.log"))?;
    let plant = Proc::spawn("plant", &launch::binary("plant")?, &plant_args, &spec.dir.join("plant.log"))?;
    Ok(Running { spec, viz, controller, plant })
}

impl Running<'_> {
    /// Whether the plant is still running.
    pub fn plant_running(&mut self) -> bool {
        matches!(self.plant.child.try_wait(), Ok(None))
    }

    /// Waits for the run to end, collects and joins the summaries.
    pub fn finish(self) -> Result<RunSummary> {
        let Running { spec, mut viz, mut controller, mut plant } = self;
        let dir = spec.dir.display().to_string();
        let plant_json = spec.dir.join("plant.json");
        let controller_json = spec.dir.join("controller.json");
        let viz_json = spec.dir.join("viz.json");
        let (plant_pid, controller_pid) = (plant.pid(), controller.pid());

        let budget = Duration::from_secs_f64(spec.duration_s + 40.0);
        let plant_status = match plant.wait_timeout(budget)? {
            Some(s) => s,
            None => plant.stop(Duration::from_secs(2))?,
        };
        let controller_status = match controller.wait_timeout(Duration::from_secs(5))? {
            Some(s) => s,
            None => controller.stop(Duration::from_secs(2))?,
        };
        let viz_status = match &mut viz {
            Some(v) => Some(match v.wait_timeout(Duration::from_secs(30))? {
                Some(s) => s,
                None => v.stop(Duration::from_secs(10))?,
            }),
            None => None,
        };
        if let Some(s) = viz_status
            && !s.success()
        {
            bail!("viz failed ({s}); see {}", spec.dir.join("viz.log").display());
        }
        if !plant_status.success() {
            bail!("the plant failed ({plant_status}); see {}", spec.dir.join("plant.log").display());
        }
        if !controller_status.success() {
            bail!("the controller failed ({controller_status}); see {}", spec.dir.join("controller.log").display());
        }
        let p: PlantSummary = read_json(&plant_json)?;
        let c: ControllerSummary = read_json(&controller_json)?;
        let accounting = Accounting::of(&p, &c);
        Ok(RunSummary {
            dir,
            namespace: spec.namespace.clone(),
            rate_hz: p.rate_hz,
            lockstep: p.lockstep,
            wait: p.wait.clone(),
            duration_s: p.duration_s,
            cycles: p.cycles,
            deadline_misses: p.deadline_misses,
            miss_rate: if p.cycles > 0 { p.deadline_misses as f64 / p.cycles as f64 } else { 0.0 },
            late_commands: p.late_commands,
            lost_samples: c.samples_lost + p.lost_commands,
            rejected_commands: p.rejected_commands,
            safe_state_ticks: p.safe_state_ticks,
            outages: p.outages,
            broken_s: p.broken_s,
            lockstep_steps_per_s: p.lockstep_steps_per_s,
            lockstep_identical: None,
            plant_pid,
            controller_pid,
            accounting,
            latency_ns: p.latency_ns.clone(),
            controller_compute_ns: c.latency_ns.compute,
            force: p.force.clone(),
            viz: if spec.viz_args.is_some() { Some(read_json(&viz_json)?) } else { None },
            plant: p,
            controller: c,
        })
    }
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
    println!(
        "  accounting: samples {} sent = {} received + {} lost + {} before join; commands {} sent = {} received + {} lost: {}",
        a.samples_sent,
        a.samples_received,
        a.samples_lost,
        a.samples_before_join,
        a.commands_sent,
        a.commands_received,
        a.commands_lost,
        if a.accounted { "all accounted" } else { "NOT ACCOUNTED" }
    );
    print_latency(&s.latency_ns);
    if let Some(v) = &s.viz {
        println!(
            "  viz: {} samples received, {} lost, {} before joining, {} folded into {} display rows",
            v.samples_received, v.samples_lost, v.samples_before_join, v.samples_decimated, v.rows_logged
        );
    }
    if let Some(r) = s.lockstep_steps_per_s {
        let same = match s.lockstep_identical {
            Some(true) => "bit-identical to the same code in one process",
            Some(false) => "NOT bit-identical to the same code in one process",
            None => "not compared",
        };
        println!("  lock-step: {r:.0} steps/s across the processes; channels {same}");
    }
    if s.outages > 0 {
        println!("  loop broken {} times, {:.3} s in all", s.outages, s.broken_s);
    }
    if let Some(f) = &s.force {
        println!(
            "  net force over {:.1} s at {} Hz: {:.2} kN/mm RMS, {:.3} kN/mm fundamental; spring alone {:.1} kN/mm: reduction x{:.2} RMS, x{:.0} fundamental",
            f.measured_s,
            f.freq_hz,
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
