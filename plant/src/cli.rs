//! The plant's command line as a library, so that `hil` starts `plant run` with the same type
//! that parses it: [`RunArgs`] (with [`RunArgs::to_args`] and [`RunArgs::config`], the one check
//! of what no single flag can check) and its fault flags, [`FaultArgs`].

use std::path::PathBuf;

use anyhow::Result;
use bridge_runtime::cli::{
    LoopArgs, bad_input, duration_s, finite, fraction_or_zero, non_negative, positive, run_time_s, tick_rate_hz, time_s,
};

mod excitation;

pub use excitation::ExcitationArgs;

use crate::faults::{CommandFaults, FaultError, FaultFile};
use crate::realtime::hold::DEFAULT_SAFE_AFTER_MISSES;
use crate::realtime::recorder::{MAX_ATTACHMENT_BYTES, RecorderConfig};
use crate::realtime::{MAX_TICK_LOG, RunConfig, SafeTorque};
use crate::{Excitation, Params};

pub use bridge_runtime::cli::RUN;

/// `plant run`: the loop flags every loop process shares, and the plant's own.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct RunArgs {
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub loop_args: LoopArgs,
    /// Tick rate, Hz (1000 to 100000).
    #[arg(long, default_value_t = 10_000.0, value_parser = tick_rate_hz)]
    pub rate_hz: f64,
    /// Run time, s (0: until SIGINT or SIGTERM).
    #[arg(long, default_value_t = 0.0, value_parser = run_time_s)]
    pub duration_s: f64,
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub excitation: ExcitationArgs,
    /// Wait for every command instead of keeping time: as fast as both processes go, and
    /// bit-identical to running plant and controller in one process.
    #[arg(long)]
    pub lockstep: bool,
    /// Lock-step: give up when one answer takes longer than this, s.
    #[arg(long, default_value_t = 2.0, value_parser = duration_s)]
    pub lockstep_timeout_s: f64,
    /// Torque held when the controller is absent or silent, N·m (default: the mean of the recent
    /// commands, i.e. zero dynamic torque with the preload kept).
    #[arg(long, allow_negative_numbers = true, value_parser = finite)]
    pub safe_torque_nm: Option<f64>,
    /// Misses in a row after which the safe torque is held.
    #[arg(long, default_value_t = DEFAULT_SAFE_AFTER_MISSES)]
    pub safe_after_misses: u64,
    /// Commands beyond ±this are refused as out of range, N·m (the drive clips at its peak).
    #[arg(long, default_value_t = 18.0, value_parser = positive)]
    pub command_limit_nm: f64,
    /// Settling time before the transmitted force is measured, s.
    #[arg(long, default_value_t = 1.0, value_parser = time_s)]
    pub settle_s: f64,
    /// Give up if no controller connects within this time, s (0: wait forever).
    #[arg(long, default_value_t = 0.0, value_parser = time_s)]
    pub start_timeout_s: f64,
    /// After the end-of-run marker, keep the samples' service open until every subscriber has
    /// left, at most this long, s (0: end at once): an observer that fell behind (viz at a low
    /// priority on a busy machine) still takes the run's last samples and its end.
    #[arg(long, default_value_t = 0.0, value_parser = time_s)]
    #[serde(default)]
    pub end_linger_s: f64,
    /// A TOML parameter file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write the run summary as JSON to this file.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Also write ticks.u32 into --out: each tick's round trip, ns (u32 LE; 0 none due,
    /// 4294967295 a deadline miss). Needs --duration-s (its buffer is filled before the loop).
    #[arg(long)]
    pub tick_log: bool,
    /// Write the latency histograms (.hgrm) into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// End the run with an error (exit 1) at the first tick outside the model's envelope
    /// (a line pressure beyond the sensors' range, a force beyond the load cell's, a non-finite
    /// state) instead of flagging it.
    #[arg(long)]
    pub stop_outside_envelope: bool,
    /// Record every sample sent, every command received and the loop's events, at the loop's
    /// full rate, into this MCAP file (tests/README.md, "Recordings"), with the run's arguments,
    /// parameters, timeline and faults attached.
    #[arg(long, value_name = "FILE.mcap")]
    #[serde(default)]
    pub record: Option<PathBuf>,
    /// With --record: attach this file too, as it is (a run spec, say; repeatable).
    #[arg(long, requires = "record", value_name = "FILE")]
    #[serde(default)]
    pub record_attach: Vec<PathBuf>,
    /// With --record: record the samples and commands of every other window of this many
    /// seconds of the run's ticks only, from the second window (the events all): the windows
    /// `hil stress --record` compares to measure what recording costs the loop. Each pause and
    /// resumption is an event.
    #[arg(long, requires = "record", value_parser = duration_s, value_name = "S")]
    #[serde(default)]
    pub record_windows_s: Option<f64>,
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub faults: FaultArgs,
}

impl RunArgs {
    /// `plant run`'s defaults, as an empty command line gives them.
    pub fn defaults() -> Result<Self> {
        Ok(bridge_runtime::cli::defaults()?)
    }

    /// The command line that gives these values to `plant`: `run` and its flags.
    pub fn to_args(&self) -> Result<Vec<String>> {
        Ok(bridge_runtime::cli::subcommand_args(RUN, self)?)
    }

    /// The run these flags ask for, checked against the parameters: what no single flag can
    /// check (the stroke, the excitation below half the rate, the safe torque within the limit,
    /// the tick log's needs, the fault file) is bad input here, the one place it is checked.
    pub fn config(&self, params: &Params) -> Result<(RunConfig, Excitation)> {
        let bad = |m: String| bad_input(anyhow::anyhow!(m));
        let excitation = self.excitation.excitation(self.rate_hz)?;
        within_stroke(excitation.amplitude_m() * 1e3, params)?;
        let safe_torque = match self.safe_torque_nm {
            Some(t) if t.abs() > self.command_limit_nm => {
                return Err(bad(format!("--safe-torque-nm must be within --command-limit-nm, got {t}")));
            }
            Some(t) => SafeTorque::Fixed(t),
            None => SafeTorque::HoldMean,
        };
        below_nyquist(excitation.max_frequency_hz(), self.rate_hz)?;
        if self.tick_log && (self.out.is_none() || self.duration_s <= 0.0) {
            return Err(bad("--tick-log needs --out (its folder) and --duration-s (its length)".to_string()));
        }
        let ticks = (self.duration_s > 0.0).then(|| (self.duration_s * self.rate_hz).round() as u64);
        if self.tick_log && ticks.is_some_and(|n| n > MAX_TICK_LOG) {
            let most_s = MAX_TICK_LOG as f64 / self.rate_hz;
            return Err(bad(format!(
                "--tick-log holds at most {MAX_TICK_LOG} ticks: at most {most_s:.0} s at --rate-hz {}",
                self.rate_hz
            )));
        }
        let faults = match self.faults.file().map_err(bad_input)? {
            Some((file, origin)) => {
                Some(crate::faults::Faults::new(&file, &origin, params, self.rate_hz).map_err(bad_input)?)
            }
            None => None,
        };
        let cfg = RunConfig {
            namespace: self.loop_args.namespace.clone(),
            rate_hz: self.rate_hz,
            ticks,
            lockstep: self.lockstep,
            wait: self.loop_args.wait,
            spin_margin_ns: self.loop_args.spin_margin_ns(),
            safe_torque,
            safe_after_misses: self.safe_after_misses.max(1),
            command_limit_nm: self.command_limit_nm,
            settle_s: self.settle_s,
            start_timeout_s: (self.start_timeout_s > 0.0).then_some(self.start_timeout_s),
            drain_ns: 1_000_000_000,
            end_linger_ns: (self.end_linger_s * 1e9) as u64,
            lockstep_timeout_ns: (self.lockstep_timeout_s * 1e9) as u64,
            out_dir: self.out.clone(),
            tick_log: self.tick_log,
            stop_outside_envelope: self.stop_outside_envelope,
            faults,
            record: self.record_config(params)?,
            parameters: crate::realtime::knobs::specs(&excitation, self.rate_hz, params, self.command_limit_nm),
        };
        Ok((cfg, excitation))
    }

    /// `--record`'s file and what it holds beside the loop's messages: the run's metadata and
    /// attachments (these arguments, the parameters, the timeline and fault files, and those of
    /// `--record-attach`), each file read here (at most 1 MiB: bad input beyond).
    fn record_config(&self, params: &Params) -> Result<Option<RecorderConfig>> {
        let Some(path) = &self.record else { return Ok(None) };
        let mut attachments = vec![
            ("plant-run.json".to_string(), "application/json".to_string(), json(self)?),
            ("params.json".to_string(), "application/json".to_string(), json(params)?),
        ];
        let files = self.excitation.timeline.iter().chain(&self.faults.faults).chain(&self.record_attach);
        for f in files {
            let data = bridge_runtime::files::read_capped(f, MAX_ATTACHMENT_BYTES).map_err(bad_input)?;
            let name = f.file_name().map_or_else(|| f.display().to_string(), |n| n.to_string_lossy().into_owned());
            let media = match f.extension().and_then(|e| e.to_str()) {
                Some("json") => "application/json",
                Some("toml") => "application/toml",
                _ => "text/plain",
            };
            attachments.push((name, media.to_string(), data.into_bytes()));
        }
        let metadata = [
            ("namespace", self.loop_args.namespace.to_string()),
            ("rate_hz", self.rate_hz.to_string()),
            ("duration_s", self.duration_s.to_string()),
            ("lockstep", self.lockstep.to_string()),
            ("wait", self.loop_args.wait.to_string()),
            ("freq_hz", self.excitation.freq_hz.to_string()),
            ("amplitude_mm", self.excitation.amplitude_mm.to_string()),
        ];
        let metadata = metadata.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
        let window_ticks = self.record_windows_s.map(|w| ((w * self.rate_hz).round() as u64).max(1));
        let loop_cpu = self.loop_args.cpu;
        Ok(Some(RecorderConfig { path: path.clone(), metadata, attachments, window_ticks, loop_cpu }))
    }
}

/// A value a recording attaches, as JSON.
fn json<T: serde::Serialize>(v: &T) -> Result<Vec<u8>> {
    Ok(serde_json::to_vec_pretty(v)?)
}

/// The excitation amplitude within the cylinder's stroke (bad input beyond it).
pub fn within_stroke(amplitude_mm: f64, params: &Params) -> Result<()> {
    let half_stroke_mm = params.cylinder.stroke_m * 0.5e3;
    if amplitude_mm > half_stroke_mm {
        let m = format!("--amplitude-mm {amplitude_mm} is beyond the cylinder's stroke (±{half_stroke_mm} mm)");
        return Err(bad_input(anyhow::anyhow!(m)));
    }
    Ok(())
}

/// The excitation's highest frequency below half the tick rate (bad input at or above it).
pub fn below_nyquist(freq_hz: f64, rate_hz: f64) -> Result<()> {
    if freq_hz * 2.0 >= rate_hz {
        let m = format!("the excitation frequency must be below half of --rate-hz {rate_hz}, got {freq_hz} Hz");
        return Err(bad_input(anyhow::anyhow!(m)));
    }
    Ok(())
}

/// A fault file, and the common cases as flags: each flag sets its key of the file
/// (of an empty one without `--faults`).
#[derive(Debug, Clone, Default, PartialEq, clap::Args, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FaultArgs {
    /// Inject the faults of this fault file (TOML; tests/README.md, "Injected faults"): delays, jitter
    /// and drops of the commands, faulty sensors, stalls of the controller's input.
    #[arg(long)]
    pub faults: Option<PathBuf>,
    /// Add this delay to every command, ms (the scenario's `command.delay_ms`).
    #[arg(long, value_parser = non_negative)]
    pub fault_delay_ms: Option<f64>,
    /// Jitter on top of it, uniform in [0, MS] (`command.jitter_ms`).
    #[arg(long, value_parser = non_negative)]
    pub fault_jitter_ms: Option<f64>,
    /// Drop each command with this probability (`command.drop`).
    #[arg(long, value_parser = fraction_or_zero)]
    pub fault_drop: Option<f64>,
    /// Gaussian noise on the load cell, its standard deviation, N
    /// (`sensors.load_cell_force_n.noise`).
    #[arg(long, value_parser = non_negative)]
    pub fault_load_cell_noise_n: Option<f64>,
    /// Seed of the faults' draws (`seed`).
    #[arg(long)]
    pub fault_seed: Option<u64>,
}

impl FaultArgs {
    /// The scenario and where it came from; `None` when no fault was asked for.
    pub fn file(&self) -> Result<Option<(FaultFile, String)>, FaultError> {
        let flagged = self.fault_delay_ms.is_some()
            || self.fault_jitter_ms.is_some()
            || self.fault_drop.is_some()
            || self.fault_load_cell_noise_n.is_some()
            || self.fault_seed.is_some();
        let (mut s, mut origin) = match &self.faults {
            Some(path) => (FaultFile::load(path)?, path.display().to_string()),
            None if flagged => (FaultFile::default(), String::new()),
            None => return Ok(None),
        };
        if self.fault_delay_ms.is_some() || self.fault_jitter_ms.is_some() || self.fault_drop.is_some() {
            let c = s.command.get_or_insert_with(CommandFaults::default);
            if let Some(d) = self.fault_delay_ms {
                (c.delay_ms, c.delay_ticks) = (d, None);
            }
            if let Some(j) = self.fault_jitter_ms {
                (c.jitter_ms, c.jitter_hgrm) = (j, None);
                c.jitter_table.clear();
            }
            c.drop = self.fault_drop.unwrap_or(c.drop);
        }
        if let Some(n) = self.fault_load_cell_noise_n {
            s.sensors.entry("load_cell_force_n".to_string()).or_default().noise = n;
        }
        s.seed = self.fault_seed.unwrap_or(s.seed);
        s.validate()?;
        if flagged {
            origin = if origin.is_empty() { "flags".into() } else { format!("{origin} and flags") };
        }
        Ok(Some((s, origin)))
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        faults: FaultArgs,
    }

    #[test]
    fn flags_set_their_keys_and_round_trip_as_arguments() {
        let parse =
            |args: &[String]| Cli::try_parse_from(std::iter::once("plant".to_string()).chain(args.iter().cloned()));
        let a = parse(&["--fault-delay-ms", "4.5", "--fault-drop", "0.01", "--fault-seed", "7"].map(String::from))
            .unwrap()
            .faults;
        let (s, origin) = a.file().unwrap().unwrap();
        let c = s.command.as_ref().unwrap();
        assert_eq!((c.delay_ms, c.drop, s.seed, origin.as_str()), (4.5, 0.01, 7, "flags"));
        assert_eq!(parse(&bridge_runtime::cli::to_args(&a).unwrap()).unwrap().faults, a);
        assert_eq!(FaultArgs::default().file().unwrap(), None);
        assert!(parse(&["--fault-drop".to_string(), "1.5".to_string()]).is_err());
    }

    /// Every field set away from its default (written out, no `..`: a new field must be added
    /// here), so that a field `to_args` left out would come back as its default.
    #[test]
    fn run_args_parse_back_from_their_own_command_line_field_for_field() {
        let a = RunArgs {
            loop_args: LoopArgs {
                domain: bridge_runtime::cli::DomainArg { domain: bridge::service::Domain::new("lab-2").unwrap() },
                namespace: bridge::Namespace::new("rt_1").unwrap(),
                wait: bridge::pacing::WaitMode::Hybrid,
                spin_margin_us: 12.5,
                cpu: Some(1),
                rt_priority: Some(80),
                mlock: true,
            },
            rate_hz: 2000.0,
            duration_s: 0.1 + 0.2,
            excitation: ExcitationArgs {
                freq_hz: 17.25,
                amplitude_mm: 0.0,
                step_to_hz: Some(18.0),
                step_at_s: Some(2.5),
                timeline: None, // conflicts with the step: set in the second round below
            },
            lockstep: true,
            lockstep_timeout_s: 7.0,
            safe_torque_nm: Some(-0.5),
            safe_after_misses: 3,
            command_limit_nm: 9.0,
            settle_s: 0.25,
            start_timeout_s: 30.0,
            end_linger_s: 10.0,
            config: Some("p a.toml".into()),
            summary: Some("plant.json".into()),
            tick_log: true,
            out: Some("runs/x".into()),
            stop_outside_envelope: true,
            record: Some("a run.mcap".into()),
            record_attach: vec!["spec.toml".into(), "notes a.txt".into()],
            record_windows_s: Some(2.5),
            faults: FaultArgs {
                faults: Some("f.toml".into()),
                fault_delay_ms: Some(1.5),
                fault_jitter_ms: Some(0.25),
                fault_drop: Some(0.01),
                fault_load_cell_noise_n: Some(5.0),
                fault_seed: Some(u64::MAX),
            },
        };
        let timeline =
            ExcitationArgs { step_to_hz: None, step_at_s: None, timeline: Some("t l.toml".into()), ..a.excitation };
        let with_timeline = RunArgs { excitation: timeline, ..a.clone() };
        for a in [a, with_timeline] {
            let args = a.to_args().unwrap();
            let back: RunArgs =
                bridge_runtime::cli::parse_subcommand_args(RUN, &args).unwrap_or_else(|e| panic!("{args:?}: {e}"));
            assert_eq!(back, a, "{args:?}");
        }
        // The defaults come from the same definition.
        let d = RunArgs::defaults().unwrap();
        assert_eq!(
            (d.rate_hz, d.safe_after_misses, d.faults),
            (10_000.0, DEFAULT_SAFE_AFTER_MISSES, FaultArgs::default())
        );
    }
}
