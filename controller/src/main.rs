//! `controller`: the controller under test, behind the bridge.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use bridge::cli::{LoopArgs, bad_input, positive};
use clap::{Parser, Subcommand};
use controller::Controller;
use controller::cli::{ModeArgs, ModeName};
use controller::realtime::{OnPlantEnd, RunConfig};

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

#[derive(clap::Args)]
struct RunArgs {
    #[command(flatten)]
    loop_args: LoopArgs,
    #[command(flatten)]
    mode: ModeArgs,
    /// The old spelling of --torque-freq-hz.
    #[arg(long, hide = true, value_parser = positive, conflicts_with = "torque_freq_hz")]
    freq_hz: Option<f64>,
    /// What to do when the plant ends its run.
    #[arg(long, value_enum, default_value_t = OnPlantEnd::Wait)]
    on_plant_end: OnPlantEnd,
    /// After this long without a sample, check whether the plant is still there, s.
    #[arg(long, default_value_t = 0.5, value_parser = positive)]
    plant_timeout_s: f64,
    /// Write the run summary as JSON to this file.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write the latency histograms (.hgrm) into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> ExitCode {
    let cli: Cli = bridge::cli::parse("controller");
    let Command::Run(args) = cli.command;
    bridge::cli::exit("controller", run(&args))
}

fn run(a: &RunArgs) -> Result<()> {
    let mut mode_args = a.mode.clone();
    mode_args.torque_freq_hz = mode_args.torque_freq_hz.or(a.freq_hz);
    let mode = mode_args.mode(ModeName::Passive, 20.0).map_err(bad_input)?;
    if let Some(p) = &a.summary {
        bridge::files::ensure_parent(p)?;
    }
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let cfg = RunConfig {
        namespace: a.loop_args.namespace.clone(),
        wait: a.loop_args.wait,
        spin_margin_ns: a.loop_args.spin_margin_ns(),
        on_plant_end: a.on_plant_end,
        out_dir: a.out.clone(),
        plant_timeout_ns: (a.plant_timeout_s * 1e9) as u64,
    };
    bridge::service::init_logging();
    bridge::signal::install_termination_handler();
    let notes = bridge::rt::apply(&a.loop_args.rt_options());
    for n in &notes {
        println!("controller: {n}");
    }
    let s = controller::realtime::run(Controller::new(mode), &cfg, notes)?;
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
        bridge::files::write_json(path, &s)?;
    }
    Ok(())
}
