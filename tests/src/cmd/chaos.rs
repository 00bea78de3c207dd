//! `hil chaos`: its flags turned into a spec, the table printed, the report written; exit 1
//! when an invariant did not hold.

use anyhow::{Result, bail};

use crate::chaos::{self, ChaosSpec};
use crate::cli::ChaosArgs;

/// Runs it.
pub fn main(a: &ChaosArgs) -> Result<()> {
    crate::launch::in_run_dir(a.out.as_deref(), "chaos-", |dir| run(a, dir))
}

fn run(a: &ChaosArgs, dir: std::path::PathBuf) -> Result<()> {
    let spec = ChaosSpec {
        rounds: a.rounds as usize,
        seed: a.seed,
        rate_hz: a.rate_hz,
        round_s: a.round_s,
        wait: a.wait,
        namespace: a
            .namespace
            .as_ref()
            .map_or_else(|| format!("hil-chaos-{}", std::process::id()), ToString::to_string),
        dir,
        under_test: a.under_test.clone(),
    };
    bridge::signal::install_termination_handler();
    let report = chaos::chaos(&spec)?;
    chaos::print(&report);
    let path = spec.dir.join("chaos.json");
    bridge_runtime::files::write_json(&path, &report)?;
    if let Some(p) = &a.json {
        bridge_runtime::files::write_json(p, &report)?;
    }
    println!("report: {}", path.display());
    if !report.invariants_held {
        bail!("{} invariants did not hold; see {}", report.failures.len(), path.display());
    }
    Ok(())
}
