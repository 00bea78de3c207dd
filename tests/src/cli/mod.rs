//! `hil`'s command line: one type per subcommand, in the vocabulary every binary shares (the
//! loop's wait modes, viz's priorities and the controller's mode flags are the same types as in
//! `plant`, `viz` and `controller`).

use std::path::PathBuf;

use bridge::Namespace;
use bridge_runtime::cli::{namespace, non_negative};
use clap::{Parser, Subcommand, ValueEnum};

mod sweeps;
mod tune;

pub use crate::spec::{LoopTransport, Placement, RunCommand, VizSink};
pub use sweeps::{ChaosArgs, ExperimentArgs, JitterShape, Load, MarginArgs, Method, StressArgs, Which};
pub use tune::{TuneArgs, TuneCommand};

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
    Schema {
        /// The folder.
        #[arg(long, default_value = "runs/schemas")]
        out: PathBuf,
    },
    /// Is this machine fit for a loop at --rate-hz: the kernel's and system's knobs checked with
    /// their fixes, other loops in the domain, and the bench's pacing probed. Exit 0 when fit,
    /// 1 when not.
    Doctor(Box<DoctorArgs>),
    /// List, read or change the parameters of a running loop (live tuning).
    Tune(Box<TuneArgs>),
    /// List the live services and nodes of a namespace in a domain (`--domain`).
    Services {
        /// Namespace to list.
        #[arg(long, env = bridge::env::NAMESPACE, default_value = bridge::service::DEFAULT_NAMESPACE, value_parser = namespace)]
        namespace: Namespace,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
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

/// `hil test`.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct TestArgs {
    /// Scenario files, or folders of them (their `*.toml`, sorted).
    #[arg(required = true, value_name = "PATH")]
    pub paths: Vec<PathBuf>,
    /// Run only the scenarios whose name or file holds this text (case-insensitive).
    #[arg(short = 'k', value_name = "PATTERN")]
    pub pattern: Option<String>,
    /// Put this controller under every scenario (as `hil run --controller-cmd` or
    /// `--controller-fmu`), in place of the one a scenario names.
    #[command(flatten)]
    pub under_test: crate::spec::UnderTest,
    /// Run lock-step scenarios in real time, at their tick rate.
    #[arg(long)]
    pub realtime: bool,
    /// Record each scenario's run at full rate: `recording.mcap` in its folder (as `hil run
    /// --record`).
    #[arg(long)]
    pub record: bool,
    /// Folder of the runs, one per scenario (default runs/test-<UTC time>); the report is
    /// `report.json` in it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub report: ReportFiles,
}

/// `hil doctor`.
#[derive(Debug, Clone, clap::Args)]
pub struct DoctorArgs {
    /// The loop's rate to judge the machine for, Hz.
    #[arg(long, default_value_t = 10_000.0, value_parser = bridge_runtime::cli::tick_rate_hz)]
    pub rate_hz: f64,
    /// How long the timing probe wakes at that rate, s.
    #[arg(long, default_value_t = 10.0, value_parser = bridge_runtime::cli::duration_s)]
    pub duration_s: f64,
    /// The wait mode probed, as the loop's `--wait` (spin: the plant and controller each take a
    /// CPU).
    #[arg(long, value_enum, default_value_t = bridge::pacing::WaitMode::Spin)]
    pub wait: bridge::pacing::WaitMode,
    /// Pin the probe to this CPU, as `--plant-cpu` pins the plant.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Probe under SCHED_FIFO at this priority, 1 to 99, as `--rt-priority`.
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    pub rt_priority: Option<i32>,
    /// First remove what dead nodes left in shared memory, in every domain (as each domain's
    /// next node would).
    #[arg(long)]
    pub clean: bool,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub report: ReportFiles,
}

/// `hil inspect`.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
#[command(group(clap::ArgGroup::new("export").multiple(true)))]
pub struct InspectArgs {
    /// The recording.
    #[arg(value_name = "FILE.mcap")]
    pub recording: PathBuf,
    /// Also write the report as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the samples (each with the command that answered it) as CSV here.
    #[arg(long, group = "export")]
    pub csv: Option<PathBuf>,
    /// Write the same table as Parquet here (`pandas.read_parquet`).
    #[arg(long, group = "export", value_name = "FILE.parquet")]
    #[serde(default)]
    pub parquet: Option<PathBuf>,
    /// With --csv or --parquet: from this simulated time, s.
    #[arg(long, requires = "export", value_parser = bridge_runtime::cli::time_s)]
    pub from_s: Option<f64>,
    /// With --csv or --parquet: to this simulated time, s.
    #[arg(long, requires = "export", value_parser = bridge_runtime::cli::time_s)]
    pub to_s: Option<f64>,
}

/// How `hil replay` plays a recording back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReplayMode {
    /// The recorded samples fed, in lock-step, to the controller under test; its commands
    /// compared with the recorded ones.
    OpenLoop,
    /// The recorded lock-step run re-run from its spec; the streams compared, hashed.
    Resim,
}

/// `hil replay`.
#[derive(clap::Args)]
pub struct ReplayArgs {
    /// The recording (`hil run --record`, or `plant run --record`: open loop only).
    #[arg(value_name = "FILE.mcap")]
    pub recording: PathBuf,
    /// open-loop or resim.
    #[arg(long, value_enum, default_value_t = ReplayMode::OpenLoop)]
    pub mode: ReplayMode,
    /// open-loop: our controller with the recorded spec's flags (its defaults for a `plant run`
    /// recording), these of its flags over them
    /// (`"--gain 0.5 --identification 0"`: the controller's mode flags, as `hil run` takes them),
    /// whichever controller the recording had.
    #[arg(long, value_name = "FLAGS", allow_hyphen_values = true, conflicts_with_all = ["controller_cmd", "controller_fmu"])]
    pub controller_flags: Option<String>,
    /// open-loop: this controller instead (as `hil run --controller-cmd` or
    /// `--controller-fmu`).
    #[command(flatten)]
    pub under_test: crate::spec::UnderTest,
    /// open-loop: how far a torque may differ from the recorded one, N·m (0: bit for bit).
    #[arg(long, default_value_t = 0.0, value_parser = non_negative)]
    pub tolerance_nm: f64,
    /// open-loop: how long one answer may take, s.
    #[arg(long, default_value_t = 2.0, value_parser = bridge_runtime::cli::duration_s)]
    pub timeout_s: f64,
    /// The replay's folder (default runs/replay-<UTC time>); the report is `replay.json` in it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub report: ReportFiles,
}

/// `hil pong`: the ponger of a stress baseline.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct PongArgs {
    /// The baseline's transport.
    #[arg(long, value_enum)]
    pub transport: Transport,
    /// Namespace of the baseline.
    #[arg(long, value_parser = namespace)]
    pub namespace: Namespace,
}

/// `hil burn`: one CPU busy for a while.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct BurnArgs {
    /// How long, s.
    #[arg(long, value_parser = non_negative)]
    pub seconds: f64,
}

/// The command line that gives `args` to `hil`'s subcommand `name` (hil starting itself).
pub fn self_args<T: serde::Serialize + clap::Args>(name: &str, args: &T) -> anyhow::Result<Vec<String>> {
    let mut v = vec![name.to_string()];
    v.extend(bridge_runtime::cli::to_args(args)?);
    Ok(v)
}

/// `hil relay`.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct RelayArgs {
    /// Namespace of the loop.
    #[arg(long, env = bridge::env::NAMESPACE, default_value = bridge::service::DEFAULT_NAMESPACE, value_parser = namespace)]
    pub namespace: Namespace,
    /// Listen here for the other relay, in Zenoh's form: `tls/0.0.0.0:7447` (with the `--tls-*`
    /// files), or `tcp/127.0.0.1:7447` (plain, loopback only unless `--insecure`).
    #[arg(long, value_parser = bridge_runtime::relay::link::endpoint, required_unless_present_any = ["connect", "gen_certs"], conflicts_with = "connect")]
    pub listen: Option<String>,
    /// Connect here to the other relay (`tls/HOST:7447`); retried until it answers.
    #[arg(long, value_parser = bridge_runtime::relay::link::endpoint)]
    pub connect: Option<String>,
    /// This relay's certificate (PEM), signed by the lab's CA: TLS with mutual authentication.
    #[arg(long, requires_all = ["tls_key", "tls_ca"])]
    pub tls_cert: Option<PathBuf>,
    /// This relay's private key (PEM).
    #[arg(long, requires_all = ["tls_cert", "tls_ca"])]
    pub tls_key: Option<PathBuf>,
    /// The lab's CA certificate (PEM): the other relay must present a certificate it signed.
    #[arg(long, requires_all = ["tls_cert", "tls_key"])]
    pub tls_ca: Option<PathBuf>,
    /// Accept only the other relay whose certificate has this name (common name), e.g.
    /// `hil-relay-controller` (default: any the lab's CA signed).
    #[arg(long, requires = "tls_ca", value_parser = certificate_name)]
    pub tls_peer_cn: Option<String>,
    /// Carry the loop over plain TCP off the loopback: nobody is authenticated, anyone who
    /// reaches the port can read the samples and send commands.
    #[arg(long, conflicts_with_all = ["tls_cert", "tls_key", "tls_ca"])]
    pub insecure: bool,
    /// Make a lab's CA and both sides' certificates in this folder, and exit.
    #[arg(long, conflicts_with_all = ["listen", "connect"])]
    pub gen_certs: Option<PathBuf>,
    /// The side this relay serves (default: that of the first plant or controller found in the
    /// domain).
    #[arg(long, value_enum)]
    pub role: Option<RelayRole>,
    /// Write the relay's summary as JSON here.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// What to do when the plant ends its run: exit (after the run's last messages) or wait for
    /// the next run.
    #[arg(long, value_enum, default_value_t = controller::realtime::OnPlantEnd::Wait)]
    pub on_plant_end: controller::realtime::OnPlantEnd,
}

/// A certificate's name as a flag gives it: 1 to 64 printable ASCII characters.
pub fn certificate_name(s: &str) -> Result<String, String> {
    if (1..=64).contains(&s.len()) && s.bytes().all(|b| b.is_ascii_graphic() || b == b' ') {
        Ok(s.to_string())
    } else {
        Err("a certificate name is 1 to 64 printable ASCII characters".into())
    }
}

/// The side a relay serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RelayRole {
    /// The plant's domain.
    Plant,
    /// The controller's domain.
    Controller,
}

/// A stress baseline's transport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Transport {
    /// Bare iceoryx2 publish-subscribe.
    Iceoryx2,
    /// Raw shared memory.
    Raw,
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::panic)]

    use super::*;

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
        let pong = PongArgs { transport: Transport::Raw, namespace: Namespace::new("p").unwrap() };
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
