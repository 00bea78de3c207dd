//! `hil`: the launcher of the HIL test bench. It starts the plant and the controller as separate
//! processes, collects their summaries, and lists what runs on the bridge.

use hil::{experiment, launch, reference, run, stress};

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};

#[derive(Parser)]
#[command(name = "hil", version, about = "HIL test bench for the Resonant EHA: run, measure, list")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plant and controller as separate processes: the paper's 20 Hz, 0.18 mm experiment with
    /// 1 N·m preload at 10 kHz by default, the adaptive controller cancelling the force, with its
    /// summary, histograms and logs in a run folder.
    Run(Box<RunArgs>),
    /// The closed loop at several rates, with same-run baselines and an optional CPU load.
    Stress {
        /// Tick rates, Hz, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "1000,10000,50000,100000")]
        rates: Vec<f64>,
        /// Time per measurement, s.
        #[arg(long, default_value_t = 3.0)]
        duration_s: f64,
        /// Wait mode of the bridge's processes: spin, block or hybrid.
        #[arg(long, default_value = "spin")]
        wait: String,
        /// Also measure a bare iceoryx2 and a raw shared-memory ping-pong on the same schedule.
        #[arg(long)]
        baseline: bool,
        /// Competing load: none, or cpu (one busy process per CPU).
        #[arg(long, default_value = "none")]
        load: String,
        /// Trials per measurement, interleaved; the table shows their medians.
        #[arg(long, default_value_t = 1)]
        repeat: usize,
        /// Also show what watching costs: per rate, one run with viz (recording) attached and
        /// detached in alternating windows, compared window against window.
        #[arg(long)]
        viz: bool,
        /// --viz: windows of that run (half of them with viz attached).
        #[arg(long, default_value_t = 12)]
        viz_windows: usize,
        /// --viz: length of a window, s.
        #[arg(long, default_value_t = 5.0)]
        viz_window_s: f64,
        /// Where the bridge's processes and viz run (the baselines are not pinned).
        #[command(flatten)]
        placement: Placement,
        /// Folder for the runs (default runs/stress-<UTC time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write the report as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// The paper's experiments through the bridge (lock-step unless --realtime).
    Experiment(Box<ExperimentArgs>),
    /// (internal) The ponger of a stress baseline.
    #[command(hide = true)]
    Pong {
        /// iceoryx2 or raw.
        #[arg(long)]
        transport: String,
        /// Namespace of the baseline.
        #[arg(long)]
        namespace: String,
    },
    /// (internal) Burn one CPU for a while.
    #[command(hide = true)]
    Burn {
        /// How long, s.
        #[arg(long)]
        seconds: f64,
    },
    /// List the live services and nodes of a namespace.
    Services {
        /// Namespace to list.
        #[arg(long, env = bridge::service::NAMESPACE_ENV, default_value = bridge::service::DEFAULT_NAMESPACE)]
        namespace: String,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum VizSink {
    /// recording.rrd in the run folder.
    Save,
    /// A local rerun viewer.
    Spawn,
    /// A running viewer at --viz-url.
    Connect,
    /// The web viewer on localhost:9090.
    Web,
    /// No viz.
    None,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Mode {
    /// Constant torque (--mean-torque-nm).
    Passive,
    /// The sinusoidal torque that cancels the force (found in process unless given).
    Sine,
    /// The adaptive controller (preload --mean-torque-nm, frequency from the LVDT).
    Adaptive,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Plant run time, s.
    #[arg(long, default_value_t = 3.0)]
    duration_s: f64,
    /// Tick rate, Hz.
    #[arg(long, default_value_t = 10_000.0)]
    rate_hz: f64,
    /// Wait mode of both processes: spin, block or hybrid.
    #[arg(long, default_value = "spin")]
    wait: String,
    /// Run folder (default runs/<UTC time>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the summary JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Namespace of the run's services (default: hil-<pid>, unique to this run).
    #[arg(long)]
    namespace: Option<String>,
    /// Controller mode.
    #[arg(long, default_value = "adaptive")]
    mode: Mode,
    /// Excitation frequency, Hz.
    #[arg(long, default_value_t = 20.0)]
    freq_hz: f64,
    /// Excitation amplitude, mm.
    #[arg(long, default_value_t = 0.18)]
    amplitude_mm: f64,
    /// Mean (preload) torque, N·m.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    mean_torque_nm: f64,
    /// sine: torque amplitude, N·m (default: the paper's procedure, searched in process).
    #[arg(long)]
    torque_amplitude_nm: Option<f64>,
    /// sine: torque phase, degrees (default: searched with the amplitude).
    #[arg(long, allow_negative_numbers = true)]
    torque_phase_deg: Option<f64>,
    /// Lock-step: the plant waits for every command and runs as fast as both processes go; the
    /// result is checked bit for bit against the same code in one process.
    #[arg(long)]
    lockstep: bool,
    /// Settling time before the net force is measured, s.
    #[arg(long, default_value_t = 1.0)]
    settle_s: f64,
    /// A TOML parameter file for the plant.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Watch or record with viz as a third process: save (recording.rrd in the run folder),
    /// spawn, connect (--viz-url), web, or none.
    #[arg(long, default_value = "save")]
    viz: VizSink,
    /// --viz connect: the viewer's gRPC URL.
    #[arg(long, default_value = "rerun+http://127.0.0.1:9876/proxy")]
    viz_url: String,
    /// Record every sample instead of the decimated view.
    #[arg(long)]
    viz_full_rate: bool,
    /// Where the processes run.
    #[command(flatten)]
    placement: Placement,
}

/// Where the loop's processes and viz run, for `hil run` and `hil stress`.
#[derive(clap::Args, Debug, Clone)]
struct Placement {
    /// viz's CPU priority: normal (it works in the loop's gap between ticks), nice, or idle
    /// (SCHED_IDLE: starved where the loop keeps every core busy; it loses samples, counted).
    #[arg(long, default_value = "normal")]
    viz_priority: String,
    /// Pin the plant to this CPU.
    #[arg(long)]
    plant_cpu: Option<usize>,
    /// Pin the controller to this CPU.
    #[arg(long)]
    controller_cpu: Option<usize>,
    /// Pin viz to this CPU.
    #[arg(long)]
    viz_cpu: Option<usize>,
}

fn check_viz_priority(priority: &str) -> Result<()> {
    if !matches!(priority, "normal" | "nice" | "idle") {
        bail!("--viz-priority must be normal, nice or idle, got {priority}");
    }
    Ok(())
}

#[derive(clap::Args)]
struct ExperimentArgs {
    #[command(subcommand)]
    which: Which,
    /// Excitation amplitude X, mm.
    #[arg(long, global = true, default_value_t = 0.18)]
    amplitude_mm: f64,
    /// Preload of the active experiments, N·m.
    #[arg(long, global = true, default_value_t = 1.0, allow_negative_numbers = true)]
    mean_torque_nm: f64,
    /// Run at the tick rate instead of in lock-step.
    #[arg(long, global = true)]
    realtime: bool,
    /// Tick rate (the model's step in lock-step), Hz.
    #[arg(long, global = true, default_value_t = 10_000.0)]
    rate_hz: f64,
    /// Settling time of the passive and searched points, s.
    #[arg(long, global = true, default_value_t = 1.5)]
    settle_s: f64,
    /// Convergence time given to the adaptive controller, s.
    #[arg(long, global = true, default_value_t = 3.0)]
    adaptive_settle_s: f64,
    /// Measuring time, s.
    #[arg(long, global = true, default_value_t = 1.0)]
    measure_s: f64,
    /// Wait mode of the processes (real time).
    #[arg(long, global = true, default_value = "spin")]
    wait: String,
    /// A TOML parameter file for the plant.
    #[arg(long, global = true)]
    config: Option<PathBuf>,
    /// Run folder (default runs/<experiment>-<UTC time>).
    #[arg(long, global = true)]
    out: Option<PathBuf>,
    /// Also write the results as JSON here.
    #[arg(long, global = true)]
    json: Option<PathBuf>,
    /// Also write the records as CSV here.
    #[arg(long, global = true)]
    csv: Option<PathBuf>,
}

#[derive(Subcommand)]
enum Which {
    /// Apparent stiffness per frequency with the motor open circuit (Figure 20).
    Passive {
        /// Excitation frequencies, Hz.
        #[arg(long, value_delimiter = ',', default_value = "5,7.5,10,12.5,15,17.5,20,22.5,25,27.5,30")]
        freqs: Vec<f64>,
    },
    /// The torque that minimises the net force per frequency (Figure 21, Table 4).
    Active {
        /// Excitation frequencies, Hz.
        #[arg(long, value_delimiter = ',', default_value = "5,7.5,10,12.5,15,17.5,20,22.5,25,27.5,30")]
        freqs: Vec<f64>,
        /// search (the paper's procedure), adaptive (the controller), or both.
        #[arg(long, default_value = "both")]
        method: Method,
    },
    /// A step of the excitation frequency mid-run, with the adaptive controller.
    Track {
        /// Frequency before the step, Hz.
        #[arg(long, default_value_t = 20.0)]
        from_hz: f64,
        /// Frequency after the step, Hz.
        #[arg(long, default_value_t = 18.0)]
        to_hz: f64,
        /// When the step comes, s (the controller starts cold at 0).
        #[arg(long, default_value_t = 4.0)]
        step_at_s: f64,
        /// How long to run after the step, s.
        #[arg(long, default_value_t = 4.0)]
        after_s: f64,
        /// The fundamental's reduction that counts as converged, dB.
        #[arg(long, default_value_t = 20.0)]
        threshold_db: f64,
    },
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Method {
    Search,
    Adaptive,
    Both,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    bridge::service::init_logging();
    let result = match cli.command {
        Command::Run(args) => run(&args),
        Command::Services { namespace, json } => services(&namespace, json),
        Command::Stress {
            rates,
            duration_s,
            wait,
            baseline,
            load,
            repeat,
            viz,
            viz_windows,
            viz_window_s,
            placement,
            out,
            json,
        } => stress_cmd(
            stress::StressSpec {
                rates,
                duration_s,
                wait,
                baseline,
                load_cpu: load == "cpu",
                with_viz: viz,
                viz_windows,
                viz_window_s,
                viz_priority: placement.viz_priority.clone(),
                plant_cpu: placement.plant_cpu,
                controller_cpu: placement.controller_cpu,
                viz_cpu: placement.viz_cpu,
                repeat,
                dir: out.unwrap_or_else(stress::default_dir),
            },
            &load,
            json,
        ),
        Command::Experiment(args) => experiment_cmd(&args),
        Command::Pong { transport, namespace } => {
            bridge::service::init_logging();
            stress::pong(&transport, &namespace).map(|_| ExitCode::SUCCESS)
        }
        Command::Burn { seconds } => {
            bridge::stress::burn(if seconds.is_finite() { seconds.clamp(0.0, 3600.0) } else { 0.0 });
            Ok(ExitCode::SUCCESS)
        }
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("hil: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn stress_cmd(mut spec: stress::StressSpec, load: &str, json: Option<PathBuf>) -> Result<ExitCode> {
    bridge::service::init_logging();
    let wait_mode: bridge::pacing::WaitMode = spec.wait.parse().map_err(anyhow::Error::msg)?;
    spec.wait = wait_mode.to_string();
    check_viz_priority(&spec.viz_priority)?;
    if spec.rates.is_empty() || spec.rates.iter().any(|r| !(r.is_finite() && (1_000.0..=100_000.0).contains(r))) {
        bail!("--rates must be within 1000..=100000 Hz, got {:?}", spec.rates);
    }
    if !(spec.duration_s.is_finite() && spec.duration_s > 0.0) {
        bail!("--duration-s must be positive, got {}", spec.duration_s);
    }
    if !(4..=1000).contains(&spec.viz_windows) {
        bail!("--viz-windows must be within 4..=1000, got {}", spec.viz_windows);
    }
    if !(spec.viz_window_s.is_finite() && spec.viz_window_s >= 2.0 * stress::VIZ_SETTLE_S) {
        bail!("--viz-window-s must be at least {} s, got {}", 2.0 * stress::VIZ_SETTLE_S, spec.viz_window_s);
    }
    if !(1..=100).contains(&spec.repeat) {
        bail!("--repeat must be within 1..=100, got {}", spec.repeat);
    }
    if load != "none" && load != "cpu" {
        bail!("unknown --load `{load}` (none or cpu)");
    }
    let report = stress::stress(&spec)?;
    stress::print(&report);
    let text = serde_json::to_string_pretty(&report)? + "\n";
    let path = spec.dir.join("stress.json");
    std::fs::write(&path, &text).with_context(|| format!("writing {}", path.display()))?;
    if let Some(p) = json {
        std::fs::write(&p, &text).with_context(|| format!("writing {}", p.display()))?;
    }
    println!("report: {}", path.display());
    Ok(ExitCode::SUCCESS)
}

fn services(namespace: &str, json: bool) -> Result<ExitCode> {
    bridge::service::init_logging();
    let ns = bridge::Namespace::new(namespace)?;
    let services = bridge::service::list_services(&ns)?;
    let nodes = bridge::service::list_nodes(&ns)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&serde_json::json!({ "services": services, "nodes": nodes }))?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("namespace {ns}: {} services, {} nodes", services.len(), nodes.len());
    for s in &services {
        println!(
            "  service {:<40} {:<18} {:<32} {} nodes",
            s.name,
            s.pattern,
            s.payload.as_deref().unwrap_or("-"),
            s.nodes
        );
    }
    for n in &nodes {
        println!("  node    {:<40} pid {:<8} {}", n.name, n.pid, n.state);
    }
    Ok(ExitCode::SUCCESS)
}

fn run(a: &RunArgs) -> Result<ExitCode> {
    let params = match &a.config {
        Some(p) => plant::Params::load(p)?,
        None => plant::Params::table3(),
    };
    if !(a.duration_s.is_finite() && a.duration_s > 0.0) {
        bail!("--duration-s must be positive, got {}", a.duration_s);
    }
    let wait: bridge::pacing::WaitMode = a.wait.parse().map_err(anyhow::Error::msg)?;
    let namespace = a.namespace.clone().unwrap_or_else(|| format!("hil-{}", std::process::id()));
    bridge::Namespace::new(&namespace)?;
    let dir = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(launch::utc_stamp()));
    let mode = match a.mode {
        Mode::Passive => controller::Mode::Passive { torque_nm: a.mean_torque_nm },
        Mode::Adaptive => {
            controller::Mode::Adaptive(controller::AdaptiveConfig { mean_nm: a.mean_torque_nm, ..Default::default() })
        }
        Mode::Sine => {
            let (amplitude_nm, phase_deg) = match (a.torque_amplitude_nm, a.torque_phase_deg) {
                (Some(t), Some(p)) => (t, p),
                (None, None) => {
                    let spec = plant::sim::SimSpec {
                        freq_hz: a.freq_hz,
                        amplitude_m: a.amplitude_mm * 1e-3,
                        mean_torque_nm: a.mean_torque_nm,
                        rate_hz: a.rate_hz,
                        ..plant::sim::SimSpec::paper(a.freq_hz)
                    };
                    spec.validate().map_err(anyhow::Error::msg)?;
                    let found = plant::sim::search_cancelling_torque(&params, &spec, 1e-4);
                    println!(
                        "torque for minimum force at {} Hz (in-process search, the paper's procedure): {:.4} N·m at {:.2}°",
                        a.freq_hz, found.torque_amplitude_nm, found.torque_phase_deg
                    );
                    (found.torque_amplitude_nm, found.torque_phase_deg)
                }
                _ => bail!("give both --torque-amplitude-nm and --torque-phase-deg, or neither"),
            };
            controller::Mode::Sine { mean_nm: a.mean_torque_nm, amplitude_nm, freq_hz: a.freq_hz, phase_deg }
        }
    };
    mode.validate().map_err(anyhow::Error::msg)?;
    let mut controller_args = run::controller_args(&mode);
    if let Some(cpu) = a.placement.controller_cpu {
        controller_args.extend(["--cpu".into(), cpu.to_string()]);
    }
    let mut plant_args = vec!["--settle-s".to_string(), a.settle_s.to_string()];
    if a.lockstep {
        plant_args.push("--lockstep".into());
    }
    if let Some(cpu) = a.placement.plant_cpu {
        plant_args.extend(["--cpu".into(), cpu.to_string()]);
    }
    if let Some(c) = &a.config {
        plant_args.extend(["--config".into(), c.display().to_string()]);
    }
    let mut viz_args = match a.viz {
        VizSink::Save => Some(vec!["--save".to_string(), dir.join("recording.rrd").display().to_string()]),
        VizSink::Spawn => Some(vec!["--spawn".to_string()]),
        VizSink::Connect => Some(vec!["--connect".to_string(), a.viz_url.clone()]),
        VizSink::Web => Some(vec!["--serve-web".to_string()]),
        VizSink::None => None,
    };
    check_viz_priority(&a.placement.viz_priority)?;
    if let Some(v) = &mut viz_args {
        v.extend(["--priority".to_string(), a.placement.viz_priority.clone()]);
        if let Some(cpu) = a.placement.viz_cpu {
            v.extend(["--cpu".to_string(), cpu.to_string()]);
        }
        if a.viz_full_rate {
            v.push("--full-rate".into());
        }
    }
    let spec = run::RunSpec {
        namespace,
        dir: dir.clone(),
        rate_hz: a.rate_hz,
        duration_s: a.duration_s,
        wait: wait.to_string(),
        freq_hz: a.freq_hz,
        amplitude_mm: a.amplitude_mm,
        controller_args,
        plant_args,
        viz_args,
    };
    let mut summary = run::run(&spec)?;
    if a.lockstep {
        // The same plant and controller code in one process must give the same bits.
        let excitation = plant::Excitation::Sine { amplitude_m: a.amplitude_mm * 1e-3, freq_hz: a.freq_hz };
        let (digest, _) = reference::lockstep_digest(&params, excitation, mode, a.rate_hz, summary.cycles, 0.0);
        summary.lockstep_identical = Some(format!("{:016x}", digest.0) == summary.plant.channels_digest);
    }
    run::print(&summary);
    let text = serde_json::to_string_pretty(&summary)? + "\n";
    let path = dir.join("summary.json");
    std::fs::write(&path, &text).with_context(|| format!("writing {}", path.display()))?;
    if let Some(p) = &a.json {
        std::fs::write(p, &text).with_context(|| format!("writing {}", p.display()))?;
    }
    println!("  summary: {}", path.display());
    let ok = summary.accounting.accounted && summary.lockstep_identical != Some(false);
    Ok(if ok { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn experiment_cmd(a: &ExperimentArgs) -> Result<ExitCode> {
    bridge::service::init_logging();
    let wait: bridge::pacing::WaitMode = a.wait.parse().map_err(anyhow::Error::msg)?;
    for (name, v) in [
        ("amplitude-mm", a.amplitude_mm),
        ("settle-s", a.settle_s),
        ("adaptive-settle-s", a.adaptive_settle_s),
        ("measure-s", a.measure_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!("--{name} must be positive, got {v}");
        }
    }
    if !(a.mean_torque_nm.is_finite()) {
        bail!("--mean-torque-nm must be finite");
    }
    let name = match &a.which {
        Which::Passive { .. } => "passive",
        Which::Active { .. } => "active",
        Which::Track { .. } => "track",
    };
    let dir = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(format!("{name}-{}", launch::utc_stamp())));
    let spec = experiment::ExperimentSpec {
        amplitude_mm: a.amplitude_mm,
        mean_torque_nm: a.mean_torque_nm,
        realtime: a.realtime,
        rate_hz: a.rate_hz,
        settle_s: a.settle_s,
        adaptive_settle_s: a.adaptive_settle_s,
        measure_s: a.measure_s,
        wait: wait.to_string(),
        dir: dir.clone(),
        config: a.config.clone(),
    };
    let check_freqs = |freqs: &[f64]| -> Result<()> {
        if freqs.is_empty() || freqs.iter().any(|f| !(f.is_finite() && *f > 0.0 && f * 2.0 < a.rate_hz)) {
            bail!("--freqs must be positive and below half of --rate-hz, got {freqs:?}");
        }
        Ok(())
    };
    let mode = if a.realtime { format!("real time, {wait}") } else { "lock-step".to_string() };
    let json = match &a.which {
        Which::Passive { freqs } => {
            check_freqs(freqs)?;
            let records = experiment::passive(&spec, freqs)?;
            println!(
                "passive sweep, motor open circuit, X = {} mm ({mode}): apparent stiffness (Figure 20)",
                a.amplitude_mm
            );
            println!("{:>8} {:>12} {:>16} {:>12}", "freq_hz", "rms_kn_mm", "fundamental_kn_mm", "rms_force_n");
            for r in &records {
                println!(
                    "{:>8} {:>12.3} {:>16.3} {:>12.1}",
                    r.freq_hz,
                    r.apparent_stiffness_rms_kn_per_mm,
                    r.apparent_stiffness_fundamental_kn_per_mm,
                    r.net_force_rms_n
                );
            }
            let at = |f: f64| records.iter().find(|r| r.freq_hz == f).map(|r| r.apparent_stiffness_rms_kn_per_mm);
            if let (Some(s5), Some(s20)) = (at(5.0), at(20.0)) {
                println!(
                    "fall of the RMS apparent stiffness from 5 to 20 Hz: {:.1} % (the paper: 40 %)",
                    100.0 * (1.0 - s20 / s5)
                );
            }
            if let Some(p) = &a.csv {
                experiment::write_csv(p, &records)?;
            }
            serde_json::to_value(&records)?
        }
        Which::Active { freqs, method } => {
            check_freqs(freqs)?;
            let per_point = match method {
                Method::Both => 2,
                _ => 1,
            };
            let bar = experiment::progress((freqs.len() * per_point) as u64, "active");
            let mut records = Vec::new();
            for &f in freqs {
                if *method != Method::Adaptive {
                    records.push(experiment::active_search(&spec, f, &bar)?);
                    bar.inc(1);
                }
                if *method != Method::Search {
                    records.push(experiment::active_adaptive(&spec, f, &bar)?);
                    bar.inc(1);
                }
            }
            bar.finish_and_clear();
            println!(
                "active, T0 = {} N·m, X = {} mm ({mode}): torque for minimum net force (Figure 21, Table 4)",
                a.mean_torque_nm, a.amplitude_mm
            );
            println!(
                "{:>8} {:<9} {:>9} {:>9} {:>10} {:>10} {:>8} {:>8} {:>10}",
                "freq_hz",
                "method",
                "torque_nm",
                "phase_deg",
                "rms_kn_mm",
                "fund_kn_mm",
                "rms_red",
                "fund_dB",
                "T/T_lossfree"
            );
            for r in &records {
                println!(
                    "{:>8} {:<9} {:>9.4} {:>9.2} {:>10.3} {:>10.4} {:>8.2} {:>8.1} {:>10.3}",
                    r.freq_hz,
                    r.method,
                    r.torque_amplitude_nm,
                    r.torque_phase_deg,
                    r.apparent_stiffness_rms_kn_per_mm,
                    r.apparent_stiffness_fundamental_kn_per_mm,
                    r.rms_reduction,
                    r.fundamental_reduction_db,
                    r.torque_over_loss_free
                );
            }
            let agreement = experiment::agreement(&records);
            for g in &agreement {
                println!(
                    "{:>8} Hz: adaptive vs search: amplitude {:+.2} %, phase {:+.2}°",
                    g.freq_hz, g.amplitude_difference_percent, g.phase_difference_deg
                );
            }
            if let Some(r) = records.iter().find(|r| r.freq_hz == 20.0) {
                println!(
                    "20 Hz: dynamic torque {:.3} N·m = {:.2} of the loss-free active torque {:.3} N·m (the paper: 0.57 of 1.15)",
                    r.torque_amplitude_nm, r.torque_over_loss_free, r.loss_free_torque_nm
                );
            }
            if let Some(p) = &a.csv {
                experiment::write_csv(p, &records)?;
            }
            serde_json::json!({ "records": records, "agreement": agreement })
        }
        Which::Track { from_hz, to_hz, step_at_s, after_s, threshold_db } => {
            check_freqs(&[*from_hz, *to_hz])?;
            if !(step_at_s.is_finite() && *step_at_s > 0.0 && after_s.is_finite() && *after_s > 1.0) {
                bail!("--step-at-s must be positive and --after-s above 1");
            }
            let r = experiment::track(&spec, *from_hz, *to_hz, *step_at_s, *after_s, *threshold_db)?;
            println!(
                "tracking a step from {} to {} Hz at {} s, adaptive controller ({mode})",
                r.from_hz, r.to_hz, r.step_at_s
            );
            println!("  fundamental before the step: {:.1} dB below the spring alone", r.reduction_before_db);
            println!("  worst period after the step: {:.1} dB", r.worst_after_db);
            match r.reconvergence_s {
                Some(t) => println!("  back to {} dB and stays there {:.3} s after the step", r.threshold_db, t),
                None => println!("  NOT back to {} dB by the end of the run", r.threshold_db),
            }
            println!(
                "  at the end: {:.1} dB, RMS reduction x{:.2}; every period in {}/periods.csv",
                r.reduction_after_db, r.rms_reduction_after, r.dir
            );
            if let Some(p) = &a.csv {
                experiment::write_csv(p, std::slice::from_ref(&r))?;
            }
            serde_json::to_value(&r)?
        }
    };
    let text = serde_json::to_string_pretty(&json)? + "\n";
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, &text).with_context(|| format!("writing {}", path.display()))?;
    if let Some(p) = &a.json {
        std::fs::write(p, &text).with_context(|| format!("writing {}", p.display()))?;
    }
    println!("results: {}", path.display());
    Ok(ExitCode::SUCCESS)
}
