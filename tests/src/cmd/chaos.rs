//! `hil chaos`: its flags turned into a spec, the table printed, the report written; exit 1
//! when an invariant did not hold.

use anyhow::{Result, bail};
use bridge::Namespace;
use bridge_runtime::cli::{duration_s, namespace, tick_rate_hz};

use crate::chaos::{self, ChaosSpec};

/// `hil chaos`.
#[derive(clap::Args)]
pub struct ChaosArgs {
    /// Rounds, one fault each (every kind once in each 11 rounds, in a seeded order).
    #[arg(long, default_value_t = 22, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub rounds: u64,
    /// Seed of the faults' order, instants and lengths.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Tick rate, Hz (1000 to 100000).
    #[arg(long, default_value_t = 2000.0, value_parser = tick_rate_hz)]
    pub rate_hz: f64,
    /// Plant run time of a round, s.
    #[arg(long, default_value_t = 1.5, value_parser = duration_s)]
    pub round_s: f64,
    /// Namespace every round uses (default: hil-chaos-<pid>).
    #[arg(long, value_parser = namespace)]
    pub namespace: Option<Namespace>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub sweep: super::SweepFlags,
}

/// Runs it.
pub fn main(a: &ChaosArgs) -> Result<()> {
    crate::launch::in_run_dir(a.sweep.out.as_deref(), "chaos-", |dir| run(a, dir))
}

fn run(a: &ChaosArgs, dir: std::path::PathBuf) -> Result<()> {
    let spec = ChaosSpec {
        rounds: a.rounds as usize,
        seed: a.seed,
        rate_hz: a.rate_hz,
        round_s: a.round_s,
        wait: a.sweep.wait,
        namespace: a
            .namespace
            .as_ref()
            .map_or_else(|| format!("hil-chaos-{}", std::process::id()), ToString::to_string),
        dir,
        under_test: a.sweep.under_test.clone(),
    };
    bridge::signal::install_termination_handler();
    let report = chaos::chaos(&spec)?;
    chaos::print(&report);
    let path = spec.dir.join("chaos.json");
    bridge_runtime::files::write_json(&path, &report)?;
    if let Some(p) = &a.sweep.json {
        bridge_runtime::files::write_json(p, &report)?;
    }
    println!("report: {}", path.display());
    if !report.invariants_held {
        bail!("{} invariants did not hold; see {}", report.failures.len(), path.display());
    }
    Ok(())
}
