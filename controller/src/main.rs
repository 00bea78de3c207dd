//! `controller`: the controller under test, behind the bridge.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use bridge::pacing::WaitMode;
use clap::{Parser, Subcommand, ValueEnum};
use controller::run::{OnPlantEnd, RunConfig};
use controller::{Controller, Mode};

#[derive(Parser)]
#[command(name = "controller", version, about = "The controller under test, behind the HIL bridge")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Answer the plant's samples in real time until SIGINT or SIGTERM.
    Run(Box<RunArgs>),
}

#[derive(Clone, Copy, ValueEnum)]
enum ModeName {
    /// A constant torque (--torque-nm).
    Passive,
    /// T0 + Ta·sin(2πft + φ) on the plant's simulated clock.
    Sine,
    /// Adaptive cancellation of the force at the excitation frequency (estimated from the
    /// test-machine LVDT unless --freq-hz is given).
    Adaptive,
}

#[derive(Clone, Copy, ValueEnum)]
enum PlantEnd {
    /// Wait for the next plant run.
    Wait,
    /// Exit with the summary.
    Exit,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Namespace of the services.
    #[arg(long, env = bridge::service::NAMESPACE_ENV, default_value = bridge::service::DEFAULT_NAMESPACE)]
    namespace: String,
    /// The controller mode.
    #[arg(long, default_value = "passive")]
    mode: ModeName,
    /// passive: the constant torque, N·m (0 = motor open circuit, 1 = the paper's preload).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    torque_nm: f64,
    /// sine, adaptive: mean torque T0 (preload), N·m.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    mean_torque_nm: f64,
    /// sine: torque amplitude Ta, N·m.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    torque_amplitude_nm: f64,
    /// sine: phase φ relative to the displacement, degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    torque_phase_deg: f64,
    /// sine: frequency, Hz (default 20); adaptive: the excitation frequency if known (default:
    /// estimated from the test-machine LVDT).
    #[arg(long)]
    freq_hz: Option<f64>,
    /// adaptive: Newton step μ of each update, in (0, 1].
    #[arg(long, default_value_t = 0.7)]
    gain: f64,
    /// adaptive: weight of each secant measurement of the secondary path, in (0, 1].
    #[arg(long, default_value_t = 0.5)]
    identification: f64,
    /// adaptive: the drive's peak torque, N·m.
    #[arg(long, default_value_t = 6.0)]
    peak_torque_nm: f64,
    /// adaptive: the drive's continuous (RMS) torque, N·m.
    #[arg(long, default_value_t = 2.1)]
    continuous_torque_nm: f64,
    /// adaptive: the largest rate of change of the torque demand, N·m/s.
    #[arg(long, default_value_t = 2000.0)]
    slew_nm_per_s: f64,
    /// adaptive: ramp time of the preload at start, s.
    #[arg(long, default_value_t = 0.1)]
    preload_ramp_s: f64,
    /// How to wait for samples: spin, block or hybrid.
    #[arg(long, default_value = "spin")]
    wait: WaitMode,
    /// hybrid: stop sleeping this long before the next sample is due, µs.
    #[arg(long, default_value_t = 20.0)]
    spin_margin_us: f64,
    /// What to do when the plant ends its run.
    #[arg(long, default_value = "wait")]
    on_plant_end: PlantEnd,
    /// After this long without a sample, check whether the plant is still there, s.
    #[arg(long, default_value_t = 0.5)]
    plant_timeout_s: f64,
    /// Pin the process to this CPU.
    #[arg(long)]
    cpu: Option<usize>,
    /// Run under SCHED_FIFO at this priority (1-99), if permitted.
    #[arg(long)]
    rt_priority: Option<i32>,
    /// Lock the process's memory (mlockall), if permitted.
    #[arg(long)]
    mlock: bool,
    /// Write the run summary as JSON to this file.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write the latency histograms (.hgrm) into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let Command::Run(args) = cli.command;
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err((status, e)) => {
            eprintln!("controller: error: {e:#}");
            ExitCode::from(status)
        }
    }
}

fn ensure_parent(path: &Path) -> anyhow::Result<()> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))
        }
        _ => Ok(()),
    }
}

fn run(a: &RunArgs) -> Result<(), (u8, anyhow::Error)> {
    let bad = |e: anyhow::Error| (2u8, e);
    let failed = |e: anyhow::Error| (1u8, e);
    let namespace = bridge::Namespace::new(&a.namespace).map_err(|e| bad(e.into()))?;
    let mode = match a.mode {
        ModeName::Passive => Mode::Passive { torque_nm: a.torque_nm },
        ModeName::Sine => Mode::Sine {
            mean_nm: a.mean_torque_nm,
            amplitude_nm: a.torque_amplitude_nm,
            freq_hz: a.freq_hz.unwrap_or(20.0),
            phase_deg: a.torque_phase_deg,
        },
        ModeName::Adaptive => Mode::Adaptive(controller::AdaptiveConfig {
            mean_nm: a.mean_torque_nm,
            freq_hz: a.freq_hz,
            gain: a.gain,
            identification: a.identification,
            preload_ramp_s: a.preload_ramp_s,
            peak_nm: a.peak_torque_nm,
            continuous_nm: a.continuous_torque_nm,
            slew_nm_per_s: a.slew_nm_per_s,
            path: controller::SecondaryPath::default(),
        }),
    };
    mode.validate().map_err(|e| bad(anyhow::anyhow!(e)))?;
    if !(a.spin_margin_us.is_finite() && a.spin_margin_us >= 0.0) {
        return Err(bad(anyhow::anyhow!("--spin-margin-us must be zero or positive")));
    }
    if !(a.plant_timeout_s.is_finite() && a.plant_timeout_s > 0.0) {
        return Err(bad(anyhow::anyhow!("--plant-timeout-s must be positive")));
    }
    if let Some(p) = &a.summary {
        ensure_parent(p).map_err(failed)?;
    }
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display())).map_err(failed)?;
    }
    let cfg = RunConfig {
        namespace,
        wait: a.wait,
        spin_margin_ns: (a.spin_margin_us * 1e3) as u64,
        on_plant_end: match a.on_plant_end {
            PlantEnd::Wait => OnPlantEnd::Wait,
            PlantEnd::Exit => OnPlantEnd::Exit,
        },
        out_dir: a.out.clone(),
        plant_timeout_ns: (a.plant_timeout_s * 1e9) as u64,
    };
    bridge::service::init_logging();
    bridge::signal::install_termination_handler();
    let notes =
        bridge::rt::apply(&bridge::rt::RtOptions { cpu: a.cpu, rt_priority: a.rt_priority, lock_memory: a.mlock });
    for n in &notes {
        println!("controller: {n}");
    }
    let s = controller::run::run(Controller::new(mode), &cfg, notes).map_err(|e| failed(e.into()))?;
    println!(
        "controller: {} samples received ({} lost, {} before joining, {} skipped), {} commands sent, {} inputs rejected; compute p50 {:.2} µs, p99 {:.2} µs",
        s.samples_received,
        s.samples_lost,
        s.samples_before_join,
        s.samples_skipped,
        s.commands_sent,
        s.inputs_rejected,
        s.latency_ns.compute.p50 as f64 * 1e-3,
        s.latency_ns.compute.p99 as f64 * 1e-3
    );
    if let Some(path) = &a.summary {
        let text = serde_json::to_string_pretty(&s).map_err(|e| failed(e.into()))?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display())).map_err(failed)?;
    }
    Ok(())
}
