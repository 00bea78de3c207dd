//! The controller's command line. [`RunnerArgs`]: the runner's flags, which every controller
//! built on the runner takes (ours, and a user's through [`crate::serve`]), also from the
//! environment that `hil --controller-cmd` sets. [`ModeArgs`]: our controller's mode flags, one
//! definition for `controller run` and every `hil` command that starts our controller: `hil`
//! flattens them into its own command line and hands the values on with [`ModeArgs::to_args`]
//! (a test parses them back).

use std::path::PathBuf;

use anyhow::Result;
use bridge_runtime::cli::{LoopArgs, finite, fraction, fraction_or_zero, non_negative, positive};

use crate::law::ControlLaw;
use crate::realtime::{OnPlantEnd, RunConfig};
use crate::{AdaptiveConfig, Mode, ModeError, SecondaryPath};

pub use bridge_runtime::cli::RUN;

/// `controller run`: the runner's flags, our controller's mode, and an old spelling.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct RunArgs {
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub runner: RunnerArgs,
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub mode: ModeArgs,
    /// Run this co-simulation FMU (FMI 2.0 or 3.0) as the control law instead of a mode of
    /// ours: the sample's fields are its inputs, its `torque_demand_nm` output the answer.
    #[arg(long, value_name = "F.fmu")]
    pub fmu: Option<PathBuf>,
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub fmu_options: FmuOptions,
    /// The old spelling of --torque-freq-hz.
    #[arg(long, hide = true, value_parser = positive, conflicts_with = "torque_freq_hz")]
    pub freq_hz: Option<f64>,
}

impl RunArgs {
    /// `controller run`'s defaults, as an empty command line gives them (the runner's flags
    /// that the environment gives, from this process's environment).
    pub fn defaults() -> Result<Self> {
        Ok(bridge_runtime::cli::defaults()?)
    }

    /// The command line that gives these values to `controller`: `run` and its flags.
    pub fn to_args(&self) -> Result<Vec<String>> {
        Ok(bridge_runtime::cli::subcommand_args(RUN, self)?)
    }
}

/// The name of `controller export-fmu`'s subcommand.
pub const EXPORT_FMU: &str = "export-fmu";

/// `controller export-fmu`: our adaptive law as an FMI 3.0 co-simulation FMU.
#[derive(Debug, Clone, clap::Args)]
pub struct ExportArgs {
    /// Where the FMU goes.
    #[arg(value_name = "OUT.fmu")]
    pub out: PathBuf,
    /// The adaptive law's numbers (`controller run`'s flags of adaptive mode), baked in as the
    /// FMU's parameters' start values.
    #[command(flatten)]
    pub mode: ModeArgs,
}

/// How an FMU's ports and parameters are given, beside `controller run --fmu` (one definition,
/// for every command that takes an FMU). Global, as hil's `--controller-fmu` is, so that a
/// command with subcommands (`hil experiment`) takes them after its subcommand too.
#[derive(Debug, Clone, Default, PartialEq, clap::Args, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FmuOptions {
    /// The FMU's map file, where its ports are not named as the contract's fields: a TOML
    /// `[map]` table of `FMU variable = "contract field"` (inputs, and the one output
    /// `torque_demand_nm`).
    #[arg(long, global = true, value_name = "M.toml")]
    pub fmu_map: Option<PathBuf>,
    /// Set an FMU parameter's start value before initialisation, within its declared min and
    /// max (repeatable).
    #[arg(long, global = true, value_name = "NAME=VALUE")]
    #[serde(default)]
    pub fmu_param: Vec<crate::fmu::FmuParam>,
}

impl FmuOptions {
    /// Whether any option is given (they need an FMU).
    pub fn is_given(&self) -> bool {
        self.fmu_map.is_some() || !self.fmu_param.is_empty()
    }
}

/// The runner's flags.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct RunnerArgs {
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub loop_args: LoopArgs,
    /// What to do when the plant ends its run.
    #[arg(long, value_enum, env = bridge::env::ON_PLANT_END, default_value_t = OnPlantEnd::Wait)]
    pub on_plant_end: OnPlantEnd,
    /// After this long without a sample, check whether the plant is still there, s.
    #[arg(long, default_value_t = 0.5, value_parser = positive)]
    pub plant_timeout_s: f64,
    /// Write the run summary as JSON to this file.
    #[arg(long, env = bridge::env::CONTROLLER_SUMMARY)]
    pub summary: Option<PathBuf>,
    /// Write the latency histograms (.hgrm) into this folder.
    #[arg(long, env = bridge::env::OUT)]
    pub out: Option<PathBuf>,
}

impl RunnerArgs {
    /// Runs `law` behind the bridge with these flags: set-up, the loop, the summary line on
    /// stdout, the summary file. `bin` names the program in its messages.
    pub fn run(&self, bin: &str, law: impl ControlLaw) -> Result<()> {
        // An unwritable --out or --summary is found now, not after the run.
        let files: Vec<&std::path::Path> = self.summary.iter().map(std::path::PathBuf::as_path).collect();
        bridge_runtime::files::check_writable(self.out.as_deref(), &files).map_err(bridge_runtime::cli::bad_input)?;
        let cfg = RunConfig {
            namespace: self.loop_args.namespace.clone(),
            wait: self.loop_args.wait,
            spin_margin_ns: self.loop_args.spin_margin_ns(),
            on_plant_end: self.on_plant_end,
            out_dir: self.out.clone(),
            plant_timeout_ns: (self.plant_timeout_s * 1e9) as u64,
        };
        self.loop_args.domain.select()?;
        bridge::service::init_logging();
        bridge::signal::install_termination_handler();
        let notes = bridge_runtime::rt::apply(&self.loop_args.rt_options());
        for n in &notes {
            println!("{bin}: {n}");
        }
        let (s, failure) = match crate::realtime::run(law, &cfg, notes) {
            Ok(s) => (s, None),
            Err(f) => (f.summary, Some(f.error)),
        };
        println!(
            "{bin}: {} samples received ({} lost, {} before joining, {} skipped), {} commands sent, {} inputs rejected; compute p50 {:.2} µs, p99 {:.2} µs",
            s.samples_received,
            s.samples_lost,
            s.samples_before_join,
            s.samples_skipped,
            s.commands_sent,
            s.inputs_rejected,
            s.latency_ns.compute.p50 as f64 * 1e-3,
            s.latency_ns.compute.p99 as f64 * 1e-3
        );
        // A failed run's summary is written too (with its `error`): what it counted is kept.
        if let Some(path) = &self.summary {
            bridge_runtime::files::write_summary(path, &s)?;
        }
        match failure {
            Some(e) => Err(e.into()),
            None => Ok(()),
        }
    }
}

/// A mode's name on the command line.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum ModeName {
    /// A constant torque (--mean-torque-nm).
    Passive,
    /// T0 + Ta·sin(2πft + φ) on the plant's simulated clock.
    Sine,
    /// Adaptive cancellation of the force at the excitation frequency (estimated from the
    /// test-machine LVDT unless --torque-freq-hz is given).
    Adaptive,
}

/// The controller's mode and its numbers (a section of a run's spec: an unknown key is refused).
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ModeArgs {
    /// The controller mode (default: passive for `controller run`, adaptive for `hil`).
    #[arg(long, value_enum)]
    pub mode: Option<ModeName>,
    /// Mean torque T0, N·m: passive's constant torque (0 = motor open circuit), the preload of
    /// sine and adaptive (the paper's is 1).
    #[arg(long, visible_alias = "torque-nm", default_value_t = 1.0, allow_negative_numbers = true, value_parser = finite)]
    pub mean_torque_nm: f64,
    /// sine: torque amplitude Ta, N·m (default 0; `hil run`: searched in process).
    #[arg(long, allow_negative_numbers = true, value_parser = finite)]
    pub torque_amplitude_nm: Option<f64>,
    /// sine: phase φ relative to the displacement, degrees (default 0; `hil run`: searched).
    #[arg(long, allow_negative_numbers = true, value_parser = finite)]
    pub torque_phase_deg: Option<f64>,
    /// sine: the frequency, Hz (default: the excitation's); adaptive: the excitation frequency
    /// if known (default: estimated from the test-machine LVDT).
    #[arg(long = "torque-freq-hz", value_parser = positive)]
    pub torque_freq_hz: Option<f64>,
    /// adaptive: Newton step μ of each update, in (0, 1].
    #[arg(long, default_value_t = 0.7, value_parser = fraction)]
    pub gain: f64,
    /// adaptive: weight of each secant measurement of the secondary path, in [0, 1] (0: the
    /// estimate stays the linear model's, eq 5).
    #[arg(long, default_value_t = 0.5, value_parser = fraction_or_zero)]
    pub identification: f64,
    /// adaptive: the drive's peak torque, N·m.
    #[arg(long, default_value_t = 6.0, value_parser = positive)]
    pub peak_torque_nm: f64,
    /// adaptive: the drive's continuous (RMS) torque, N·m.
    #[arg(long, default_value_t = 2.1, value_parser = positive)]
    pub continuous_torque_nm: f64,
    /// adaptive: the largest rate of change of the torque demand, N·m/s.
    #[arg(long, default_value_t = 2000.0, value_parser = positive)]
    pub slew_nm_per_s: f64,
    /// adaptive: ramp time of the preload at start, s.
    #[arg(long, default_value_t = 0.1, value_parser = non_negative)]
    pub preload_ramp_s: f64,
}

impl ModeArgs {
    /// The mode, with `default` where no `--mode` was given and `excitation_hz` for sine's
    /// frequency where no `--torque-freq-hz` was.
    pub fn mode(&self, default: ModeName, excitation_hz: f64) -> Result<Mode, ModeError> {
        let mode = match self.mode.unwrap_or(default) {
            ModeName::Passive => Mode::Passive { torque_nm: self.mean_torque_nm },
            ModeName::Sine => Mode::Sine {
                mean_nm: self.mean_torque_nm,
                amplitude_nm: self.torque_amplitude_nm.unwrap_or(0.0),
                freq_hz: self.torque_freq_hz.unwrap_or(excitation_hz),
                phase_deg: self.torque_phase_deg.unwrap_or(0.0),
            },
            ModeName::Adaptive => Mode::Adaptive(AdaptiveConfig {
                mean_nm: self.mean_torque_nm,
                freq_hz: self.torque_freq_hz,
                gain: self.gain,
                identification: self.identification,
                preload_ramp_s: self.preload_ramp_s,
                peak_nm: self.peak_torque_nm,
                continuous_nm: self.continuous_torque_nm,
                slew_nm_per_s: self.slew_nm_per_s,
                path: SecondaryPath::default(),
            }),
        };
        mode.validate()?;
        Ok(mode)
    }

    /// The flags of a mode (those it does not use keep their defaults).
    pub fn from_mode(mode: &Mode) -> Self {
        let d = AdaptiveConfig::default();
        let mut a = Self {
            mode: Some(ModeName::Passive),
            mean_torque_nm: 0.0,
            torque_amplitude_nm: None,
            torque_phase_deg: None,
            torque_freq_hz: None,
            gain: d.gain,
            identification: d.identification,
            peak_torque_nm: d.peak_nm,
            continuous_torque_nm: d.continuous_nm,
            slew_nm_per_s: d.slew_nm_per_s,
            preload_ramp_s: d.preload_ramp_s,
        };
        match mode {
            Mode::Passive { torque_nm } => a.mean_torque_nm = *torque_nm,
            Mode::Sine { mean_nm, amplitude_nm, freq_hz, phase_deg } => {
                a.mode = Some(ModeName::Sine);
                (a.mean_torque_nm, a.torque_amplitude_nm) = (*mean_nm, Some(*amplitude_nm));
                (a.torque_phase_deg, a.torque_freq_hz) = (Some(*phase_deg), Some(*freq_hz));
            }
            Mode::Adaptive(c) => {
                a.mode = Some(ModeName::Adaptive);
                (a.mean_torque_nm, a.torque_freq_hz, a.gain, a.identification) =
                    (c.mean_nm, c.freq_hz, c.gain, c.identification);
                (a.peak_torque_nm, a.continuous_torque_nm) = (c.peak_nm, c.continuous_nm);
                (a.slew_nm_per_s, a.preload_ramp_s) = (c.slew_nm_per_s, c.preload_ramp_s);
            }
        }
        a
    }

    /// The flags that give these values to `controller run` (every number exactly: Rust prints
    /// an f64 so that it parses back to the same bits).
    pub fn to_args(&self) -> Result<Vec<String>> {
        Ok(bridge_runtime::cli::to_args(self)?)
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        mode: ModeArgs,
    }

    fn parse(args: &[String]) -> ModeArgs {
        Cli::try_parse_from(std::iter::once("controller".to_string()).chain(args.iter().cloned())).unwrap().mode
    }

    #[test]
    fn the_flags_handed_on_parse_back_to_the_same_mode() {
        let modes = [
            Mode::Passive { torque_nm: 0.0 },
            Mode::Passive { torque_nm: -0.1 },
            Mode::Sine { mean_nm: 1.0, amplitude_nm: 0.575_123_456_789, freq_hz: 20.0, phase_deg: -97.3 },
            Mode::Adaptive(AdaptiveConfig::default()),
            Mode::Adaptive(AdaptiveConfig { freq_hz: Some(17.5), gain: 0.1 + 0.2, ..AdaptiveConfig::default() }),
        ];
        for mode in modes {
            let args = ModeArgs::from_mode(&mode);
            let back = parse(&args.to_args().unwrap());
            assert_eq!(back, args, "{:?}", args.to_args());
            assert_eq!(back.mode(ModeName::Passive, 20.0).unwrap(), mode);
        }
    }

    /// Every field away from its default, written out (no `..`: a new field must be added
    /// here), so that a field `to_args` left out comes back as its default.
    #[test]
    fn run_args_parse_back_from_their_own_command_line_field_for_field() {
        let a = RunArgs {
            runner: RunnerArgs {
                loop_args: LoopArgs {
                    domain: bridge_runtime::cli::DomainArg {
                        domain: bridge::service::Domain::new("remote-1").unwrap(),
                    },
                    namespace: bridge::Namespace::new("ns_9").unwrap(),
                    wait: bridge::pacing::WaitMode::Block,
                    spin_margin_us: 7.5,
                    cpu: Some(0),
                    rt_priority: Some(1),
                    mlock: true,
                },
                on_plant_end: OnPlantEnd::Exit,
                plant_timeout_s: 0.25,
                summary: Some("c d/controller.json".into()),
                out: Some("runs/y".into()),
            },
            mode: ModeArgs {
                mode: Some(ModeName::Sine),
                mean_torque_nm: -1.5,
                torque_amplitude_nm: Some(0.1 + 0.2),
                torque_phase_deg: Some(-97.25),
                torque_freq_hz: None,
                gain: 0.5,
                identification: 0.0,
                peak_torque_nm: 5.0,
                continuous_torque_nm: 2.0,
                slew_nm_per_s: 100.0,
                preload_ramp_s: 0.0,
            },
            fmu: Some("a b/law.fmu".into()),
            fmu_options: FmuOptions {
                fmu_map: Some("map.toml".into()),
                fmu_param: vec!["k=0.25".parse().unwrap(), "T0=-1e-3".parse().unwrap()],
            },
            freq_hz: Some(19.5),
        };
        let args = a.to_args().unwrap();
        let back: RunArgs =
            bridge_runtime::cli::parse_subcommand_args(RUN, &args).unwrap_or_else(|e| panic!("{args:?}: {e}"));
        assert_eq!(back, a, "{args:?}");
    }

    #[test]
    fn the_old_spelling_of_the_passive_torque_still_works() {
        let a = parse(&["--mode".into(), "passive".into(), "--torque-nm".into(), "0.5".into()]);
        assert_eq!(a.mode(ModeName::Adaptive, 20.0).unwrap(), Mode::Passive { torque_nm: 0.5 });
        assert!(Cli::try_parse_from(["c", "--gain", "1.5"]).is_err());
    }
}
