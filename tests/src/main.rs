//! `hil`: the launcher of the HIL test bench. It starts the plant and the controller as separate
//! processes, collects their summaries, and lists what runs on the bridge.

use hil::{launch, reference, run, stress};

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
    /// 1 N·m preload at 10 kHz by default, with its summary, histograms and logs in a run folder.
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
        /// Folder for the runs (default runs/stress-<UTC time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write the report as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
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
    #[arg(long, default_value = "sine")]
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
    /// Pin the plant to this CPU.
    #[arg(long)]
    plant_cpu: Option<usize>,
    /// Pin the controller to this CPU.
    #[arg(long)]
    controller_cpu: Option<usize>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run(&args),
        Command::Services { namespace, json } => services(&namespace, json),
        Command::Stress { rates, duration_s, wait, baseline, load, repeat, out, json } => stress_cmd(
            stress::StressSpec {
                rates,
                duration_s,
                wait,
                baseline,
                load_cpu: load == "cpu",
                repeat,
                dir: out.unwrap_or_else(stress::default_dir),
            },
            &load,
            json,
        ),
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
    if spec.rates.is_empty() || spec.rates.iter().any(|r| !(r.is_finite() && (1_000.0..=100_000.0).contains(r))) {
        bail!("--rates must be within 1000..=100000 Hz, got {:?}", spec.rates);
    }
    if !(spec.duration_s.is_finite() && spec.duration_s > 0.0) {
        bail!("--duration-s must be positive, got {}", spec.duration_s);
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
    if let Some(cpu) = a.controller_cpu {
        controller_args.extend(["--cpu".into(), cpu.to_string()]);
    }
    let mut plant_args = vec!["--settle-s".to_string(), a.settle_s.to_string()];
    if a.lockstep {
        plant_args.push("--lockstep".into());
    }
    if let Some(cpu) = a.plant_cpu {
        plant_args.extend(["--cpu".into(), cpu.to_string()]);
    }
    if let Some(c) = &a.config {
        plant_args.extend(["--config".into(), c.display().to_string()]);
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
