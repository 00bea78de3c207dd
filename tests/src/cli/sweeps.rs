//! The command lines of `hil`'s sweeps and trials: `stress`, `experiment`, `chaos`, `margin`.

use std::path::PathBuf;

use bridge::Namespace;
use bridge::pacing::WaitMode;
use bridge_runtime::cli::{
    Values, duration_s, excitation_hz, excitation_values, finite, fraction_or_zero, fraction_or_zero_values, namespace,
    non_negative_values, positive, tick_rate_hz,
};
use clap::{Subcommand, ValueEnum};
use controller::cli::ModeArgs;

use super::{LoopTransport, Placement};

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
    /// controller in a domain of its own, joined by two relays over mutual TLS on 127.0.0.1), each row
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
    /// Also show what recording costs: per rate, one run recorded (`--record`) in every other
    /// window and not in the others, compared window against window.
    #[arg(long)]
    pub record: bool,
    /// --viz, --record: windows of that run, 4 to 1000 (half of them with viz attached, or
    /// recorded; the noise floor compares the others in two halves).
    #[arg(long = "windows", visible_alias = "viz-windows", default_value_t = 12,
          value_parser = clap::value_parser!(u64).range(4..=1000))]
    pub viz_windows: u64,
    /// --viz, --record: length of a window, s (at least 2 s).
    #[arg(long = "window-s", visible_alias = "viz-window-s", default_value_t = 5.0, value_parser = positive)]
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
    #[command(flatten)]
    #[allow(missing_docs)]
    pub under_test: crate::spec::UnderTest,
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
    #[arg(long, global = true, default_value_t = 1.5, value_parser = duration_s)]
    pub settle_s: f64,
    /// Convergence time given to the adaptive controller, s.
    #[arg(long, global = true, default_value_t = 3.0, value_parser = duration_s)]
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
    #[command(flatten)]
    #[allow(missing_docs)]
    pub under_test: crate::spec::UnderTest,
    /// Inject the faults of this scenario file into the plant in every run (TOML;
    /// tests/README.md, "Injected faults"); the search's in-process model has none.
    #[arg(long, global = true)]
    pub faults: Option<PathBuf>,
    /// Record each run at full rate: `recording.mcap` in its folder (as `hil run --record`).
    #[arg(long, global = true)]
    pub record: bool,
}

/// The experiments.
#[derive(Subcommand)]
pub enum Which {
    /// Apparent stiffness per frequency with the motor open circuit (Figure 20), or with the
    /// controller under test (--controller-cmd) in its place.
    Passive {
        /// Excitation frequencies, Hz: a list (`5,20`), a range START:STOP:STEP, or both.
        #[arg(long, default_value = "5:30:2.5", value_parser = excitation_values)]
        freqs: Values,
    },
    /// The torque that minimises the net force per frequency (Figure 21, Table 4).
    Active {
        /// Excitation frequencies, Hz: a list (`5,20`), a range START:STOP:STEP, or both.
        #[arg(long, default_value = "5:30:2.5", value_parser = excitation_values)]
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
    #[command(flatten)]
    #[allow(missing_docs)]
    pub under_test: crate::spec::UnderTest,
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
    #[arg(long, default_value_t = 20.0, value_parser = excitation_hz)]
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
    #[command(flatten)]
    #[allow(missing_docs)]
    pub under_test: crate::spec::UnderTest,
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
