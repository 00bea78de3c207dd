//! `controller`: the controller under test, behind the bridge.

use std::process::ExitCode;

use anyhow::{Result, bail};
use bridge_runtime::cli::bad_input;
use clap::{Parser, Subcommand};
use controller::Controller;
use controller::cli::{ExportArgs, ModeName, RunArgs};
use controller::fmu::{FmuLaw, FmuSource, MapFile, export};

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
    /// Write our adaptive law as an FMI 3.0 co-simulation FMU (its library is the
    /// `controller-fmu` crate, built beside this binary), the flags' numbers its parameters'
    /// start values.
    #[command(name = controller::cli::EXPORT_FMU)]
    ExportFmu(Box<ExportArgs>),
}

fn main() -> ExitCode {
    let cli: Cli = bridge_runtime::cli::parse("controller");
    match cli.command {
        Command::Run(args) => bridge_runtime::cli::exit("controller", run(&args)),
        Command::ExportFmu(args) => bridge_runtime::cli::exit("controller", export_fmu(&args)),
    }
}

/// The FMU of our adaptive law, from the library beside this binary.
fn export_fmu(a: &ExportArgs) -> Result<()> {
    let exe = std::env::current_exe()?;
    let library = export::LIBRARY.beside(&exe).map_err(bad_input)?;
    export::export(&library, &a.mode, &a.out).map_err(|e| match e {
        export::ExportError::Flags(_) => bad_input(e),
        other => other.into(),
    })?;
    println!(
        "wrote {} (FMI 3.0 co-simulation, model identifier {})",
        a.out.display(),
        export::LIBRARY.model_identifier
    );
    Ok(())
}

fn run(a: &RunArgs) -> Result<()> {
    if let Some(fmu) = &a.fmu {
        return run_fmu(a, fmu);
    }
    if a.fmu_options.is_given() {
        bail!(bad_input(anyhow::anyhow!("--fmu-map and --fmu-param need --fmu")));
    }
    let mut mode_args = a.mode.clone();
    mode_args.torque_freq_hz = mode_args.torque_freq_hz.or(a.freq_hz);
    let mode = mode_args.mode(ModeName::Passive, 20.0).map_err(bad_input)?;
    a.runner.run("controller", Controller::new(mode))
}

/// The FMU as the law: unpacked into the run folder (--out, else the temporary folder), removed
/// when the run ends.
fn run_fmu(a: &RunArgs, fmu: &std::path::Path) -> Result<()> {
    if a.mode.mode.is_some() {
        bail!(bad_input(anyhow::anyhow!("--mode and --fmu: give one law")));
    }
    let map = a.fmu_options.fmu_map.as_deref().map(MapFile::load).transpose().map_err(bad_input)?;
    let unpack_in = a.runner.out.clone().unwrap_or_else(std::env::temp_dir);
    std::fs::create_dir_all(&unpack_in)
        .map_err(|e| bad_input(anyhow::anyhow!("--out {}: {e}", unpack_in.display())))?;
    let src = FmuSource { fmu, map: map.as_ref(), params: &a.fmu_options.fmu_param, unpack_in: &unpack_in };
    let law = FmuLaw::load(&src).map_err(bad_input)?;
    a.runner.run("controller", law)
}
