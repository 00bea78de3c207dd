//! `hil run`: one run of the loop's processes, its summary printed and written.

use std::path::PathBuf;

use anyhow::{Result, bail};
use bridge_runtime::cli::bad_input;
use controller::Mode;

use crate::reference;
use crate::session;
use crate::spec::{self, CheckedSpec, Prepared, RunSpec};

/// `hil run`: a run's spec, and what to do with it.
#[derive(clap::Args)]
pub struct RunCommand {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub spec: RunSpec,
    /// Run the spec in this TOML file (as `--print-spec` writes it; keys it leaves out take
    /// their defaults); the flags given beside it override its keys.
    #[arg(long = "spec", value_name = "FILE.toml")]
    pub spec_file: Option<PathBuf>,
    /// Print the run's spec as TOML and exit without running it.
    #[arg(long)]
    pub print_spec: bool,
}

/// Runs it (or prints its spec). `explicit`: the clap ids of the flags given on the command
/// line, which override a spec file's keys. SIGINT or SIGTERM stops the run cleanly: its summary
/// is written, exit status 0.
pub fn main(cmd: &RunCommand, explicit: &[String]) -> Result<()> {
    let a = spec::resolve(&cmd.spec, cmd.spec_file.as_deref(), explicit)?;
    if cmd.print_spec {
        print!("{}", a.to_toml()?);
        return Ok(());
    }
    bridge::signal::install_termination_handler();
    let summary = execute(&a, true)?;
    session::print(&summary);
    let path = std::path::Path::new(&summary.dir).join(SUMMARY_FILE);
    if let Some(p) = &a.json {
        bridge_runtime::files::write_json(p, &summary.json())?;
    }
    println!("  summary: {}", path.display());
    if !summary.accounting.accounted {
        bail!("the run does not account for every sample; see {}", path.display());
    }
    if summary.lockstep_identical == Some(false) {
        bail!("the lock-step run is not bit-identical to the same code in one process; see {}", path.display());
    }
    Ok(())
}

/// The run's summary in its folder.
pub const SUMMARY_FILE: &str = "summary.json";

/// Runs the spec (in lock-step, checked against the same code in one process) and writes its
/// summary into its folder ([`SUMMARY_FILE`]). `announce`: say, in real time, how to tune it.
pub fn execute(a: &CheckedSpec, announce: bool) -> Result<session::RunSummary> {
    let Prepared { launch, params, mode } = a.prepare()?;
    if announce && !a.lockstep {
        let ns = &launch.plant.loop_args.namespace;
        println!("namespace {ns}: its parameters change live with `hil tune --namespace {ns} list`");
    }
    let excitation = launch.plant.excitation.excitation(launch.plant.rate_hz)?;
    let dir = launch.dir.clone();
    let faults = a.faults.file().map_err(bad_input)?;
    let mut summary = session::run(&launch)?;
    summary.spec = Some(RunSpec::clone(a));
    if a.lockstep && a.under_test.is_ours() {
        summary.lockstep_identical = same_as_in_process(a, &params, (excitation, mode), faults.as_ref(), &summary)?;
    }
    bridge_runtime::files::write_json(&dir.join(SUMMARY_FILE), &summary.json())?;
    Ok(summary)
}

/// Whether the lock-step run's channels are those of the same plant and controller code in one
/// process, with the same faults (input stalls and the safe state they lead to included).
fn same_as_in_process(
    a: &RunSpec,
    params: &plant::Params,
    (excitation, mode): (plant::Excitation, Mode),
    file: Option<&(plant::faults::FaultFile, String)>,
    summary: &session::RunSummary,
) -> Result<Option<bool>> {
    let faults = match file {
        Some((s, origin)) => Some(plant::faults::Faults::new(s, origin, params, a.rate_hz)?),
        None => None,
    };
    let loop_spec = reference::LoopSpec {
        excitation,
        mode,
        rate_hz: a.rate_hz,
        ticks: summary.plant.cycles,
        safe_torque: plant::realtime::SafeTorque::HoldMean,
        faults,
    };
    let (digest, _) = reference::lockstep_digest(params, loop_spec);
    Ok(Some(format!("{:016x}", digest.0) == summary.plant.channels_digest))
}
