//! `controller`: the controller under test, behind the bridge.

use std::process::ExitCode;

use anyhow::Result;
use bridge::cli::bad_input;
use clap::{Parser, Subcommand};
use controller::Controller;
use controller::cli::{ModeName, RunArgs};

#[derive(Parser)]
#[command(name = "controller", version, about = "The controller under test, behind the HIL bridge")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Answer the plant's samples in real time until SIGINT or SIGTERM.
    #[command(name = controller::cli::RUN)]
    Run(Box<RunArgs>),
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
    a.runner.run("controller", Controller::new(mode))
}
