//! `viz`: watch the rig live in Rerun, or record it, without ever slowing the loop.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use bridge_runtime::cli::bad_input;
use bridge_runtime::cli::viz::{LiveArgs, PeriodsArgs, SinkArgs};
use clap::{Parser, Subcommand};
use viz::sink::{self, Sink};

#[derive(Parser)]
#[command(name = "viz", version, about = "Live Rerun view of the Resonant EHA HIL bridge, and recordings")]
#[command(args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    live: LiveArgs,
}

#[derive(Subcommand)]
enum Command {
    /// The experiments' sweeps (hil experiment --json) and Bode plots (plant linear --json) as a
    /// recording.
    Experiment {
        /// Result files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[command(flatten)]
        sink: SinkArgs,
    },
    /// A run's period log (periods.csv) as a recording on simulated time, all of it or a window
    /// (hil test's evidence for a failing check).
    #[command(name = bridge_runtime::cli::viz::PERIODS)]
    Periods(PeriodsArgs),
}

fn main() -> ExitCode {
    let cli: Cli = bridge_runtime::cli::parse("viz");
    bridge::service::init_logging();
    let result = match &cli.command {
        Some(Command::Experiment { files, sink }) => experiment(files, &Sink::of(sink)),
        Some(Command::Periods(a)) => periods(a),
        None => live(&cli.live),
    };
    bridge_runtime::cli::exit("viz", result)
}

fn live(a: &LiveArgs) -> Result<()> {
    a.domain.select()?;
    // An unwritable --summary or --save is found now, not after the run.
    let files: Vec<&std::path::Path> = a.summary.iter().chain(a.sink.save.iter()).map(PathBuf::as_path).collect();
    bridge_runtime::files::check_writable(None, &files).map_err(bridge_runtime::cli::bad_input)?;
    bridge::signal::install_termination_handler();
    // A timer slack of 1 ns, so that wake-ups land in the loop's gap; a CPU of its own if given.
    for note in bridge_runtime::rt::apply(&bridge_runtime::rt::RtOptions {
        cpu: a.cpu,
        ..bridge_runtime::rt::RtOptions::default()
    }) {
        println!("viz: {note}");
    }
    if let Err(e) = a.priority.apply() {
        println!("viz: {}", e.note());
    }
    let rec = sink::open("resonant_eha_hil", &Sink::of(&a.sink), viz::layout::live_blueprint())?;
    println!("viz: watching namespace {} (domain {}); see {}", a.namespace, a.domain.domain, rec.where_to_look);
    let cfg = viz::live::LiveConfig {
        namespace: a.namespace.clone(),
        display_hz: a.display_hz,
        full_rate: a.full_rate,
        exit_on_end: a.exit_on_end,
        duration_s: a.duration_s,
        spring_stiffness_n_per_m: a.spring_stiffness_n_per_m,
        poll_ms: a.poll_ms.clamp(1, 1000),
        flush_ms: a.flush_ms.clamp(10, 10_000),
    };
    let summary = viz::live::run(&cfg, &rec.stream)?;
    rec.stream.flush_blocking().context("flushing the recording")?;
    println!("{}", summary.line());
    if let Some(path) = &a.summary {
        bridge_runtime::files::write_summary(path, &summary)?;
    }
    Ok(())
}

fn experiment(files: &[PathBuf], sink: &Sink) -> Result<()> {
    // Every file is read before a viewer is started or a recording begun.
    let mut read = Vec::new();
    for f in files {
        read.push(viz::experiment::read(f).map_err(bad_input)?);
    }
    let rec = sink::open("resonant_eha_experiments", sink, viz::layout::experiment_blueprint())?;
    for (f, v) in files.iter().zip(&read) {
        let what = viz::experiment::log_file(&rec.stream, v)?;
        println!("viz: {}: {what}", f.display());
    }
    rec.stream.flush_blocking().context("flushing the recording")?;
    println!("viz: see {}", rec.where_to_look);
    Ok(())
}

fn periods(a: &PeriodsArgs) -> Result<()> {
    let periods = viz::periods::read(a).map_err(bad_input)?;
    let rec = sink::open("resonant_eha_periods", &Sink::of(&a.sink), viz::layout::periods_blueprint())?;
    viz::periods::log(&rec.stream, &periods, a.spring_n_per_m)?;
    rec.stream.flush_blocking().context("flushing the recording")?;
    println!("viz: {} periods of {}; see {}", periods.len(), a.periods.display(), rec.where_to_look);
    Ok(())
}
