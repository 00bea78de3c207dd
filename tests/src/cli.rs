//! `hil`'s command line: one type per subcommand, in the vocabulary every binary shares (the
//! loop's wait modes, viz's priorities and the controller's mode flags are the same types as in
//! `plant`, `viz` and `controller`).

use std::path::PathBuf;

use bridge::Namespace;
use bridge::cli::{
    Values, duration_s, finite, fraction_or_zero, fraction_or_zero_values, namespace, non_negative,
    non_negative_values, positive, positive_values, tick_rate_hz,
};
use bridge::pacing::WaitMode;
use clap::{Parser, Subcommand, ValueEnum};
use controller::cli::ModeArgs;

pub use crate::spec::{LoopTransport, Placement, RunCommand, VizSink};

/// The HIL test bench.
#[derive(Parser)]
#[command(name = "hil", version, about = "HIL test bench for the Resonant EHA: run, measure, list")]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub domain: bridge::cli::DomainArg,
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
    /// The paper's experiments through the bridge (lock-step unless --realtime).
    Experiment(Box<ExperimentArgs>),
    /// The loop under seeded faults (kill -9, SIGSTOP, restarts, hostile commands, a second
    /// controller, a stray service), one per round, with the invariants checked after each.
    Chaos(Box<ChaosArgs>),
    /// How much injected delay, jitter, loss or sensor noise the controller under test
    /// survives: one dimension swept, a run per value (lock-step unless --realtime), the margin
    /// and, for a delay, the margin the adaptive update law predicts.
    Margin(Box<MarginArgs>),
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
/// The name of `hil relay`'s subcommand (hil starts its own relays).
pub const RELAY: &str = "relay";
/// The name of the stress baselines' ponger subcommand.
pub const PONG: &str = "pong";
/// The name of the CPU burner subcommand (`hil stress --load cpu`).
pub const BURN: &str = "burn";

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
    v.extend(bridge::cli::to_args(args)?);
    Ok(v)
}

/// `hil relay`.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct RelayArgs {
    /// Namespace of the loop.
    #[arg(long, env = bridge::env::NAMESPACE, default_value = bridge::service::DEFAULT_NAMESPACE, value_parser = namespace)]
    pub namespace: Namespace,
    /// Listen here for the other relay, in Zenoh's form (`tcp/0.0.0.0:7447`).
    #[arg(long, value_parser = endpoint, required_unless_present = "connect", conflicts_with = "connect")]
    pub listen: Option<String>,
    /// Connect here to the other relay (`tcp/HOST:7447`); retried until it answers.
    #[arg(long, value_parser = endpoint)]
    pub connect: Option<String>,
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

/// The side a relay serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RelayRole {
    /// The plant's domain.
    Plant,
    /// The controller's domain.
    Controller,
}

/// A Zenoh endpoint: `<protocol>/<address>`, e.g. `tcp/127.0.0.1:7447`.
pub fn endpoint(s: &str) -> Result<String, String> {
    s.parse::<zenoh::config::EndPoint>()
        .map(|_| s.to_string())
        .map_err(|e| format!("not a Zenoh endpoint (tcp/HOST:PORT): {e}"))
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

/// A competing load for `hil stress`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Load {
    /// None.
    None,
    /// One busy process per CPU.
    Cpu,
}

/// `hil stress`.
#[derive(clap::Args)]
pub struct StressArgs {
    /// Tick rates, Hz, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1000,10000,50000,100000", value_parser = tick_rate_hz)]
    pub rates: Vec<f64>,
    /// The loops measured, comma-separated: local (one domain, shared memory) and zenoh (the
    /// controller in a domain of its own, joined by two relays over TCP on 127.0.0.1), each row
    /// beside the other in the same run.
    #[arg(long, value_delimiter = ',', value_enum, default_value = "local")]
    pub transport: Vec<LoopTransport>,
    /// Time per measurement, s.
    #[arg(long, default_value_t = 3.0, value_parser = duration_s)]
    pub duration_s: f64,
    /// Wait mode of the bridge's processes.
    #[arg(long, value_enum, default_value_t = WaitMode::Spin)]
    pub wait: WaitMode,
    /// Also measure a bare iceoryx2 and a raw shared-memory ping-pong on the same schedule.
    #[arg(long)]
    pub baseline: bool,
    /// Competing load.
    #[arg(long, value_enum, default_value_t = Load::None)]
    pub load: Load,
    /// Trials per measurement, interleaved; the table shows their medians.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub repeat: u64,
    /// Also show what watching costs: per rate, one run with viz (recording) attached and
    /// detached in alternating windows, compared window against window.
    #[arg(long)]
    pub viz: bool,
    /// --viz: windows of that run, 4 to 1000 (half of them with viz attached; the noise floor
    /// compares the detached ones in two halves).
    #[arg(long, default_value_t = 12, value_parser = clap::value_parser!(u64).range(4..=1000))]
    pub viz_windows: u64,
    /// --viz: length of a window, s (at least 2 s).
    #[arg(long, default_value_t = 5.0, value_parser = positive)]
    pub viz_window_s: f64,
    /// Where the bridge's processes and viz run (the baselines are not pinned).
    #[command(flatten)]
    pub placement: Placement,
    /// Folder for the runs (default runs/stress-<UTC time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the report as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Test this controller instead of ours: a command line, run as `sh -c 'exec CMD'` with what it
    /// needs to join the run in its environment: `HIL_NAMESPACE`, `HIL_DOMAIN`, `HIL_WAIT`,
    /// `HIL_ON_PLANT_END=exit`, `HIL_CONTROLLER_SUMMARY`, `HIL_OUT`, `HIL_RATE_HZ` and
    /// `HIL_EXCITATION_HZ`.
    #[arg(long, value_name = "CMD ARGS")]
    pub controller_cmd: Option<String>,
}

/// `hil experiment`.
#[derive(clap::Args)]
pub struct ExperimentArgs {
    /// Which experiment.
    #[command(subcommand)]
    pub which: Which,
    /// Excitation amplitude X, mm.
    #[arg(long, global = true, default_value_t = 0.18, value_parser = positive)]
    pub amplitude_mm: f64,
    /// Preload of the active experiments, N·m.
    #[arg(long, global = true, default_value_t = 1.0, allow_negative_numbers = true, value_parser = finite)]
    pub mean_torque_nm: f64,
    /// Run at the tick rate instead of in lock-step.
    #[arg(long, global = true)]
    pub realtime: bool,
    /// Tick rate (the model's step in lock-step), Hz.
    #[arg(long, global = true, default_value_t = 10_000.0, value_parser = tick_rate_hz)]
    pub rate_hz: f64,
    /// Settling time of the passive and searched points, s.
    #[arg(long, global = true, default_value_t = 1.5, value_parser = positive)]
    pub settle_s: f64,
    /// Convergence time given to the adaptive controller, s.
    #[arg(long, global = true, default_value_t = 3.0, value_parser = positive)]
    pub adaptive_settle_s: f64,
    /// Measuring time, s.
    #[arg(long, global = true, default_value_t = 1.0, value_parser = positive)]
    pub measure_s: f64,
    /// Wait mode of the processes (real time).
    #[arg(long, global = true, value_enum, default_value_t = WaitMode::Spin)]
    pub wait: WaitMode,
    /// A TOML parameter file for the plant.
    #[arg(long, global = true)]
    pub config: Option<PathBuf>,
    /// Run folder (default runs/<experiment>-<UTC time>).
    #[arg(long, global = true)]
    pub out: Option<PathBuf>,
    /// Also write the results as JSON here.
    #[arg(long, global = true)]
    pub json: Option<PathBuf>,
    /// Also write the records as CSV here.
    #[arg(long, global = true)]
    pub csv: Option<PathBuf>,
    /// Test this controller instead of ours (in place of the adaptive controller and of the passive
    /// sweep's open circuit; the search stays the paper's procedure): a command line, run as `sh -c
    /// 'exec CMD'` with what it needs to join the run in its environment: `HIL_NAMESPACE`,
    /// `HIL_DOMAIN`, `HIL_WAIT`, `HIL_ON_PLANT_END=exit`, `HIL_CONTROLLER_SUMMARY`, `HIL_OUT`,
    /// `HIL_RATE_HZ` and `HIL_EXCITATION_HZ`.
    #[arg(long, global = true, value_name = "CMD ARGS")]
    pub controller_cmd: Option<String>,
    /// Inject the faults of this scenario file into the plant in every run (TOML; README,
    /// "Injected faults"); the search's in-process model has none.
    #[arg(long, global = true)]
    pub faults: Option<PathBuf>,
}

/// The experiments.
#[derive(Subcommand)]
pub enum Which {
    /// Apparent stiffness per frequency with the motor open circuit (Figure 20), or with the
    /// controller under test (--controller-cmd) in its place.
    Passive {
        /// Excitation frequencies, Hz: a list (`5,20`), a range START:STOP:STEP, or both.
        #[arg(long, default_value = "5:30:2.5", value_parser = positive_values)]
        freqs: Values,
    },
    /// The torque that minimises the net force per frequency (Figure 21, Table 4).
    Active {
        /// Excitation frequencies, Hz: a list (`5,20`), a range START:STOP:STEP, or both.
        #[arg(long, default_value = "5:30:2.5", value_parser = positive_values)]
        freqs: Values,
        /// search (the paper's procedure), adaptive (the controller), or both.
        #[arg(long, value_enum, default_value_t = Method::Both)]
        method: Method,
    },
    /// A step of the excitation frequency mid-run, with the controller under test (ours: the
    /// adaptive controller).
    Track {
        /// Frequency before the step, Hz.
        #[arg(long, default_value_t = 20.0, value_parser = positive)]
        from_hz: f64,
        /// Frequency after the step, Hz.
        #[arg(long, default_value_t = 18.0, value_parser = positive)]
        to_hz: f64,
        /// When the step comes, s (the controller starts cold at 0).
        #[arg(long, default_value_t = 4.0, value_parser = positive)]
        step_at_s: f64,
        /// How long to run after the step, s (more than 1).
        #[arg(long, default_value_t = 4.0, value_parser = positive)]
        after_s: f64,
        /// The fundamental's reduction that counts as converged, dB.
        #[arg(long, default_value_t = 20.0, value_parser = finite)]
        threshold_db: f64,
    },
}

impl Which {
    /// The experiment's name (its JSON file and run folder).
    pub fn name(&self) -> &'static str {
        match self {
            Which::Passive { .. } => "passive",
            Which::Active { .. } => "active",
            Which::Track { .. } => "track",
        }
    }
}

/// How the active experiment finds its torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// The paper's procedure: a sinusoidal demand searched run by run.
    Search,
    /// The adaptive controller.
    Adaptive,
    /// Both, and how well they agree.
    Both,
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
    /// Wait mode of plant and controller.
    #[arg(long, value_enum, default_value_t = WaitMode::Spin)]
    pub wait: WaitMode,
    /// Folder of the rounds (default runs/chaos-<UTC time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the report JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Namespace every round uses (default: hil-chaos-<pid>).
    #[arg(long, value_parser = namespace)]
    pub namespace: Option<Namespace>,
    /// Test this controller instead of ours: a command line, run as `sh -c 'exec CMD'` with what it
    /// needs to join the run in its environment: `HIL_NAMESPACE`, `HIL_DOMAIN`, `HIL_WAIT`,
    /// `HIL_ON_PLANT_END=wait` (chaos ends it with SIGTERM), `HIL_CONTROLLER_SUMMARY`, `HIL_OUT`,
    /// `HIL_RATE_HZ` and `HIL_EXCITATION_HZ`.
    #[arg(long, value_name = "CMD ARGS")]
    pub controller_cmd: Option<String>,
}

/// The shape of `hil margin --jitter-ms`'s jitter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum JitterShape {
    /// Uniform in [0, value].
    Uniform,
    /// Normal, the value its standard deviation.
    Normal,
}

/// `hil margin`: give exactly one of --delay-ms, --jitter-ms, --drop, --noise.
#[derive(clap::Args)]
pub struct MarginArgs {
    /// Sweep an added command delay over these values, ms (a list, a range START:STOP:STEP, or
    /// both).
    #[arg(long, value_parser = non_negative_values)]
    pub delay_ms: Option<Values>,
    /// Sweep command jitter over these values, ms (its width or standard deviation).
    #[arg(long, value_parser = non_negative_values)]
    pub jitter_ms: Option<Values>,
    /// --jitter-ms: its shape.
    #[arg(long, value_enum, default_value_t = JitterShape::Uniform)]
    pub jitter_distribution: JitterShape,
    /// Sweep the probability that a command is dropped over these values.
    #[arg(long, value_parser = fraction_or_zero_values)]
    pub drop: Option<Values>,
    /// Sweep gaussian noise on --channel over these standard deviations (its unit: N, Pa, ...).
    #[arg(long, value_parser = non_negative_values)]
    pub noise: Option<Values>,
    /// --noise: the sensor channel.
    #[arg(long, default_value = "load_cell_force_n")]
    pub channel: String,
    /// Faults held fixed beside the swept one (a scenario file).
    #[arg(long)]
    pub faults: Option<PathBuf>,
    /// Excitation frequency, Hz.
    #[arg(long, default_value_t = 20.0, value_parser = positive)]
    pub freq_hz: f64,
    /// Excitation amplitude, mm.
    #[arg(long, default_value_t = 0.18, value_parser = positive)]
    pub amplitude_mm: f64,
    /// Tick rate, Hz (1000 to 100000).
    #[arg(long, default_value_t = 10_000.0, value_parser = tick_rate_hz)]
    pub rate_hz: f64,
    /// On the clock instead of in lock-step.
    #[arg(long)]
    pub realtime: bool,
    /// Wait mode of the processes (real time).
    #[arg(long, value_enum, default_value_t = WaitMode::Spin)]
    pub wait: WaitMode,
    /// Length of each run, periods of the excitation (300: 15 s at 20 Hz).
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u32).range(10..=100_000))]
    pub periods: u32,
    /// The run's figures are those of its last this many periods.
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub measure_periods: u32,
    /// Converged: the force's fundamental over the measured periods is below this fraction of
    /// the spring alone's (k·X).
    #[arg(long, default_value_t = 0.01, value_parser = fraction_or_zero)]
    pub threshold: f64,
    /// The controller's mode and numbers (default: adaptive), e.g. --identification 0 to hold
    /// its secondary-path estimate at the model's.
    #[command(flatten)]
    pub controller: ModeArgs,
    /// Test this controller instead of ours: a command line, run as `sh -c 'exec CMD'` with what it
    /// needs to join the run in its environment: `HIL_NAMESPACE`, `HIL_DOMAIN`, `HIL_WAIT`,
    /// `HIL_ON_PLANT_END=exit`, `HIL_CONTROLLER_SUMMARY`, `HIL_OUT`, `HIL_RATE_HZ` and
    /// `HIL_EXCITATION_HZ`.
    #[arg(long, value_name = "CMD ARGS")]
    pub controller_cmd: Option<String>,
    /// A TOML parameter file for the plant.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Run folder (default runs/margin-<UTC time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the report JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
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
            connect: Some("tcp/127.0.0.1:7447".into()),
            role: Some(RelayRole::Controller),
            summary: Some("relay controller.json".into()),
            on_plant_end: controller::realtime::OnPlantEnd::Exit,
        };
        match parse(self_args(RELAY, &relay).unwrap()) {
            Command::Relay(back) => assert_eq!(*back, relay),
            _ => panic!("not a relay"),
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
