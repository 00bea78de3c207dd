//! `hil chaos`: its flags turned into a spec, the table printed, the report written; exit 1
//! when an invariant did not hold.

use anyhow::{Result, bail};
use bridge::Namespace;
use bridge_runtime::cli::{duration_s, namespace, tick_rate_hz};

use crate::chaos::{self, ChaosSpec, Fault};
use crate::spec::LoopTransport;

/// A fault kind by its name in the report.
fn fault_kind(s: &str) -> Result<Fault, String> {
    Fault::deck(true).into_iter().find(|f| f.name() == s).ok_or_else(|| {
        let names: Vec<&str> = Fault::deck(true).iter().map(|f| f.name()).collect();
        format!("not a fault kind: {} (one of {})", s, names.join(", "))
    })
}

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
    /// What carries each round's loop: `local` (one domain, shared memory), or `zenoh` (the
    /// controller in a domain of its own, joined to the plant's by two relays over mutual TLS
    /// with a lab made in the round's folder, as across hosts), which deals the relays' faults
    /// too (kill9_relay_plant_side, kill9_relay_controller_side, sigstop_relay, intruder_relay).
    #[arg(long, value_enum, default_value_t = LoopTransport::Local)]
    pub transport: LoopTransport,
    /// Deal only these kinds (comma-separated names, as the report gives them), e.g.
    /// `--only kill9_relay_plant_side,sigstop_relay`.
    #[arg(long, value_delimiter = ',', value_parser = fault_kind)]
    pub only: Vec<Fault>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub sweep: super::SweepFlags,
}

/// Runs it.
pub fn main(a: &ChaosArgs) -> Result<()> {
    if let (LoopTransport::Local, Some(f)) = (a.transport, a.only.iter().find(|f| Fault::ACROSS_HOSTS.contains(f))) {
        let m = format!("--only {}: a relay's fault, dealt with --transport zenoh only", f.name());
        return Err(bridge_runtime::cli::bad_input(anyhow::anyhow!(m)));
    }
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
        transport: a.transport,
        only: a.only.clone(),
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
