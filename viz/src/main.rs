//! `viz`: watch the rig live in Rerun, or record it, without ever slowing the loop.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use bridge::Namespace;
use bridge::cli::{bad_input, positive};
use bridge::rt::ObserverPriority;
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

#[derive(clap::Args)]
struct SinkArgs {
    /// Start a local `rerun` viewer (pip install rerun-sdk==0.36.3) and stream to it.
    #[arg(long, group = "sink")]
    spawn: bool,
    /// Stream to a running viewer over gRPC.
    #[arg(long, group = "sink", num_args = 0..=1, default_missing_value = sink::DEFAULT_URL, value_name = "URL")]
    connect: Option<String>,
    /// Serve the web viewer on localhost (HTTP --web-port, gRPC --grpc-port).
    #[arg(long, group = "sink")]
    serve_web: bool,
    /// Write an .rrd recording.
    #[arg(long, group = "sink", value_name = "FILE.rrd")]
    save: Option<PathBuf>,
    /// --serve-web: gRPC port.
    #[arg(long, default_value_t = 9876)]
    grpc_port: u16,
    /// --serve-web: web viewer port.
    #[arg(long, default_value_t = 9090)]
    web_port: u16,
}

impl SinkArgs {
    fn sink(&self) -> Sink {
        if let Some(path) = &self.save {
            Sink::Save(path.clone())
        } else if let Some(url) = &self.connect {
            Sink::Connect(url.clone())
        } else if self.serve_web {
            Sink::ServeWeb { grpc_port: self.grpc_port, web_port: self.web_port }
        } else {
            Sink::Spawn
        }
    }
}

#[derive(clap::Args)]
struct LiveArgs {
    /// Namespace of the bridge to watch.
    #[arg(long, env = bridge::service::NAMESPACE_ENV, default_value = bridge::service::DEFAULT_NAMESPACE, value_parser = bridge::cli::namespace)]
    namespace: Namespace,
    #[command(flatten)]
    domain: bridge::cli::DomainArg,
    #[command(flatten)]
    sink: SinkArgs,
    /// Display buckets per second of simulated time (each keeps the min and max of its samples).
    #[arg(long, default_value_t = 200.0, value_parser = positive)]
    display_hz: f64,
    /// Log every sample instead of decimating (for --save).
    #[arg(long)]
    full_rate: bool,
    /// Exit when the plant ends its run.
    #[arg(long)]
    exit_on_end: bool,
    /// Exit after this long, s.
    #[arg(long, value_parser = positive)]
    duration_s: Option<f64>,
    /// Flex plate stiffness for the spring-alone force k·x, N/m (Table 3).
    #[arg(long, default_value_t = 14.6e6, value_parser = positive)]
    spring_stiffness_n_per_m: f64,
    /// Time between two drains of the buffers, ms (each lands in the loop's idle gap, just
    /// after a tick has been answered; the 4096-sample buffer holds 0.4 s at 10 kHz).
    #[arg(long, default_value_t = 10)]
    poll_ms: u64,
    /// Time between two sends of the collected columns to the viewer or file, ms.
    #[arg(long, default_value_t = 500)]
    flush_ms: u64,
    /// CPU priority: normal (with a 0.1 ms time slice, so that its wake-ups preempt the loop's
    /// busy-polling within 0.1 ms, near the gap it aims at, and yield soon), nice (nice 19), or
    /// idle (SCHED_IDLE: it runs only when a core has nothing else to do; where the loop keeps
    /// every core busy it is starved, loses samples (counted) and still runs at random times).
    #[arg(long, value_enum, default_value_t = ObserverPriority::Normal)]
    priority: ObserverPriority,
    /// Pin viz to this CPU (one the loop does not use, where there is one).
    #[arg(long)]
    cpu: Option<usize>,
    /// Write what the view received as JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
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
}

fn main() -> ExitCode {
    let cli: Cli = bridge::cli::parse("viz");
    bridge::service::init_logging();
    let result = match &cli.command {
        Some(Command::Experiment { files, sink }) => experiment(files, &sink.sink()),
        None => live(&cli.live),
    };
    bridge::cli::exit("viz", result)
}

fn live(a: &LiveArgs) -> Result<()> {
    a.domain.select()?;
    bridge::signal::install_termination_handler();
    // A timer slack of 1 ns, so that wake-ups land in the loop's gap; a CPU of its own if given.
    for note in bridge::rt::apply(&bridge::rt::RtOptions { cpu: a.cpu, ..bridge::rt::RtOptions::default() }) {
        println!("viz: {note}");
    }
    if let Err(e) = a.priority.apply() {
        println!("viz: {}", e.note());
    }
    let rec = sink::open("resonant_eha_hil", &a.sink.sink(), viz::layout::live_blueprint())?;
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
        bridge::files::write_json(path, &summary)?;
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
        let what = viz::experiment::log_file(&rec.stream, f, v).map_err(bad_input)?;
        println!("viz: {}: {what}", f.display());
    }
    rec.stream.flush_blocking().context("flushing the recording")?;
    println!("viz: see {}", rec.where_to_look);
    Ok(())
}
