//! `hil`'s command line, one module per subcommand: its flags (clap derive, in the vocabulary
//! every binary shares: the loop's wait modes, viz's priorities and the controller's mode flags
//! are the same types as in `plant`, `viz` and `controller`), checked and turned into the
//! library's specs, its report printed and written. This module holds what they share: the
//! subcommands' list, their names and the report files.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

pub mod baseline;
pub mod chaos;
pub mod doctor;
pub mod experiment;
pub mod inspect;
pub mod margin;
pub mod relay;
pub mod replay;
pub mod run;
pub mod schema;
pub mod services;
pub mod stress;
pub mod test;
pub mod tune;

use baseline::{BurnArgs, PongArgs};
use chaos::ChaosArgs;
use doctor::DoctorArgs;
use experiment::ExperimentArgs;
use inspect::InspectArgs;
use margin::MarginArgs;
use relay::RelayArgs;
use replay::ReplayArgs;
use run::RunCommand;
use schema::SchemaArgs;
use services::ServicesArgs;
use stress::StressArgs;
use test::TestArgs;
use tune::TuneArgs;

/// The HIL test bench.
#[derive(Parser)]
#[command(name = "hil", version, about = "HIL test bench for the Resonant EHA: run, measure, list")]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub domain: bridge_runtime::cli::DomainArg,
}

/// `hil`'s subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Plant and controller as separate processes: the paper's 20 Hz, 0.18 mm experiment with
    /// 1 N·m preload at 10 kHz by default, the adaptive controller cancelling the force, with its
    /// summary, histograms and logs in a run folder.
    #[command(name = RUN)]
    Run(Box<RunCommand>),
    /// The closed loop at several rates, with same-run baselines and an optional CPU load.
    Stress(Box<StressArgs>),
    /// The paper's experiments through the bridge (lock-step unless --realtime). A controller
    /// under test (--controller-cmd, --controller-fmu) replaces the adaptive controller and the
    /// passive sweep's open circuit; the search stays the paper's procedure.
    Experiment(Box<ExperimentArgs>),
    /// The loop under seeded faults (kill -9, SIGSTOP, restarts, hostile commands, a second
    /// controller, a stray service), one per round, with the invariants checked after each.
    Chaos(Box<ChaosArgs>),
    /// How much injected delay, jitter, loss or sensor noise the controller under test
    /// survives: one dimension swept, a run per value (lock-step unless --realtime), the margin
    /// and, for a delay, the margin the adaptive update law predicts.
    Margin(Box<MarginArgs>),
    /// Run scenario files (TOML: a run spec, a timeline, faults and `[[expect]]` checks; lock-step
    /// and seeded unless a scenario says `realtime = true`): one line per check, exit 0 when all
    /// pass, 1 when one fails, 2 on a bad scenario; JUnit XML with --junit.
    #[command(name = TEST)]
    Test(Box<TestArgs>),
    /// What a recording (`--record F.mcap`) holds: its channels and counts, gaps, events,
    /// attachments; a window of it as CSV (--csv) or Parquet (--parquet). Exit 1 when it is cut
    /// short.
    Inspect(Box<InspectArgs>),
    /// Play a recording back: open loop (its samples fed to the controller under test, its
    /// commands compared with the recorded ones) or resimulated from its spec (the streams
    /// hashed). Exit 0 when they agree, 1 when they diverge.
    #[command(name = REPLAY)]
    Replay(Box<ReplayArgs>),
    /// Carry a namespace's loop between two domains (two hosts) over Zenoh: one relay in the
    /// plant's domain, one in the controller's, one listening, one connecting.
    #[command(name = RELAY)]
    Relay(Box<RelayArgs>),
    /// (internal) The ponger of a stress baseline.
    #[command(name = PONG, hide = true)]
    Pong(PongArgs),
    /// (internal) Burn one CPU for a while.
    #[command(name = BURN, hide = true)]
    Burn(BurnArgs),
    /// Write the JSON Schema of every file the bench writes (summary.json, the processes'
    /// summaries, the experiments' and margin's results, the run spec) into a folder.
    Schema(SchemaArgs),
    /// Is this machine fit for a loop at --rate-hz: the kernel's and system's knobs checked with
    /// their fixes, other loops in the domain, and the bench's pacing probed. Exit 0 when fit,
    /// 1 when not.
    Doctor(Box<DoctorArgs>),
    /// List, read or change the parameters of a running loop (live tuning).
    Tune(Box<TuneArgs>),
    /// List the live services and nodes of a namespace in a domain (`--domain`).
    Services(ServicesArgs),
}

/// The name of `hil run`'s subcommand.
pub const RUN: &str = "run";
/// The name of `hil replay`'s subcommand.
pub const REPLAY: &str = "replay";
/// The name of `hil test`'s subcommand.
pub const TEST: &str = "test";
/// The name of `hil relay`'s subcommand (hil starts its own relays).
pub const RELAY: &str = "relay";
/// The name of the stress baselines' ponger subcommand.
pub const PONG: &str = "pong";
/// The name of the CPU burner subcommand (`hil stress --load cpu`).
pub const BURN: &str = "burn";

/// Where a verdict's report is written besides its run folder (`hil test`, `hil replay`,
/// `hil doctor`): the report's JSON and JUnit XML (for `hil test`, a testsuite per scenario and
/// a testcase per expectation; for `hil doctor`, a testcase per check and one for the verdict).
#[derive(Debug, Clone, PartialEq, Default, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct ReportFiles {
    /// Also write the report JSON here.
    #[arg(long)]
    #[serde(default)]
    pub json: Option<PathBuf>,
    /// Write a JUnit XML report here.
    #[arg(long)]
    #[serde(default)]
    pub junit: Option<PathBuf>,
}

impl ReportFiles {
    /// The files asked for (to check that they can be written before the run).
    pub fn paths(&self) -> Vec<&std::path::Path> {
        [self.json.as_deref(), self.junit.as_deref()].into_iter().flatten().collect()
    }

    /// Writes `report` as JSON and, when asked, the JUnit XML `junit` makes.
    pub fn write(&self, report: &impl serde::Serialize, junit: impl FnOnce() -> String) -> anyhow::Result<()> {
        if let Some(p) = &self.json {
            bridge_runtime::files::write_json(p, report)?;
        }
        if let Some(p) = &self.junit {
            bridge_runtime::files::write_atomic(p, junit().as_bytes())?;
        }
        Ok(())
    }
}

/// The flags hil's sweeps and trials share (`stress`, `experiment`, `chaos`, `margin`): how the
/// loop's processes wait, where the runs and the report go, and the controller under test. Global,
/// so that `hil experiment` takes them after its subcommand too.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepFlags {
    /// Wait mode of the loop's processes (in real time).
    #[arg(long, global = true, value_enum, default_value_t = bridge::pacing::WaitMode::Spin)]
    pub wait: bridge::pacing::WaitMode,
    /// Folder of the runs (default runs/<subcommand>-<UTC time>: stress-, chaos-, margin-, or
    /// the experiment's name).
    #[arg(long, global = true)]
    pub out: Option<PathBuf>,
    /// Also write the report (the experiment's results) as JSON here.
    #[arg(long, global = true)]
    pub json: Option<PathBuf>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub under_test: crate::spec::UnderTest,
}

/// The command line that gives `args` to `hil`'s subcommand `name` (hil starting itself).
pub fn self_args<T: serde::Serialize + clap::Args>(name: &str, args: &T) -> anyhow::Result<Vec<String>> {
    Ok(bridge_runtime::cli::subcommand_args(name, args)?)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::panic)]

    use bridge::Namespace;

    use super::relay::RelayRole;
    use super::*;
    use crate::stress::baseline::Transport;

    fn parse(args: Vec<String>) -> Command {
        Cli::try_parse_from(std::iter::once("hil".to_string()).chain(args)).unwrap().command
    }

    /// hil's own subcommands that hil starts (relays, pongers, burners) parse back from the
    /// command lines it gives them, every field away from its default and written out.
    #[test]
    fn the_subcommands_hil_starts_itself_parse_back_field_for_field() {
        let relay = RelayArgs {
            namespace: Namespace::new("relayed").unwrap(),
            listen: None,
            connect: Some("tls/127.0.0.1:7447".into()),
            tls_cert: Some("lab/controller.pem".into()),
            tls_key: Some("lab/controller.key".into()),
            tls_ca: Some("lab/ca.pem".into()),
            tls_peer_cn: Some("hil relay plant".into()),
            insecure: false,
            gen_certs: None,
            role: Some(RelayRole::Controller),
            summary: Some("relay controller.json".into()),
            on_plant_end: controller::realtime::OnPlantEnd::Exit,
            lease_ms: 1500,
        };
        let plain = RelayArgs {
            connect: Some("tcp/10.0.0.2:7447".into()),
            insecure: true,
            tls_cert: None,
            tls_key: None,
            tls_ca: None,
            tls_peer_cn: None,
            ..relay.clone()
        };
        let lab = RelayArgs { connect: None, gen_certs: Some("my lab".into()), ..plain.clone() };
        for r in [relay, plain, lab] {
            match parse(self_args(RELAY, &r).unwrap()) {
                Command::Relay(back) => assert_eq!(*back, r),
                _ => panic!("not a relay"),
            }
        }
        let pong = PongArgs { transport: Transport::Raw, namespace: Namespace::new("p").unwrap(), cpu: Some(1) };
        match parse(self_args(PONG, &pong).unwrap()) {
            Command::Pong(back) => assert_eq!(back, pong),
            _ => panic!("not a ponger"),
        }
        let burn = BurnArgs { seconds: 0.1 + 0.2 };
        match parse(self_args(BURN, &burn).unwrap()) {
            Command::Burn(back) => assert_eq!(back, burn),
            _ => panic!("not a burner"),
        }
    }
}
