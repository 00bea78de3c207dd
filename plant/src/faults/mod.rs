//! Faults the plant injects (`plant run --faults F`): the plant owns the clock, so an injected
//! fault is exact in time, and in lock-step deterministic for a seed. The controller is not told:
//! no sample carries a flag of it; the summary's `faults` counts what was done.
//!
//! - [`file`]: the fault file (TOML), checked.
//! - [`command_path`]: between the command that came on time and the drive (delay, jitter,
//!   drops, bursts, duplicates, reordering).
//! - [`sensor_path`]: between the model and the sample sent, per channel (delay, bias, drift,
//!   noise, saturation, quantisation, stuck-at, dropout).
//!
//! The bridge's own counts stay the transport's: a command dropped here came on time
//! (`on_time_commands`), is never `lost_commands`, and is counted in `faults.command.dropped`.
//! The force figures are the rig's true force: a faulty load cell misleads the controller, not
//! the measurement.

pub mod command_path;
pub mod file;
pub mod sensor_path;

use std::f64::consts::TAU;

use bridge::Channels;
use bridge::summary::FaultSummary;

use crate::Params;
use command_path::CommandPath;
pub use file::{CommandFaults, Distribution, FaultFile, InputStall, Missing, SensorFaults};
use sensor_path::{Quantiser, SensorPath};

/// Why a fault file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum FaultError {
    /// A file could not be read, or is not valid TOML for a fault file (unknown key, wrong type).
    #[error(transparent)]
    Config(#[from] crate::config_file::ConfigError),
    /// The jitter's `.hgrm` file is not a percentile distribution.
    #[error("{path}: {message}")]
    Hgrm {
        /// The file.
        path: String,
        /// What is wrong, with its line.
        message: String,
    },
    /// A value is out of its range.
    #[error("fault `{field}` must be {rule}, got {value}")]
    Invalid {
        /// Dotted name of the key, as in the file.
        field: String,
        /// What it must be.
        rule: &'static str,
        /// The value found.
        value: f64,
    },
    /// Two keys that exclude each other.
    #[error("fault section `{section}`: give `{first}` or `{second}`, not both")]
    Both {
        /// The section.
        section: String,
        /// One key.
        first: &'static str,
        /// The other.
        second: &'static str,
    },
    /// A sensor section names no channel.
    #[error("fault section `sensors.{name}`: no such channel (one of {})", Channels::NAMES.join(", "))]
    Channel {
        /// The name given.
        name: String,
    },
}

/// A span of simulated time, [start, stop).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Window {
    start_s: f64,
    stop_s: f64,
}

impl Window {
    fn new(start_s: f64, stop_s: Option<f64>) -> Self {
        Self { start_s, stop_s: stop_s.unwrap_or(f64::INFINITY) }
    }

    #[inline]
    fn contains(&self, t: f64) -> bool {
        t >= self.start_s && t < self.stop_s
    }
}

fn missing_name(m: Missing) -> &'static str {
    match m {
        Missing::Hold => "hold",
        Missing::Zero => "zero",
    }
}

/// A fault file made ready for a run: its delay lines and generators allocated.
#[derive(Clone)]
pub struct Faults {
    file: FaultFile,
    origin: String,
    command: Option<CommandPath>,
    sensors: Option<SensorPath>,
    stalls: Vec<Window>,
    withheld: u64,
}

impl std::fmt::Debug for Faults {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Faults").field("origin", &self.origin).field("file", &self.file).finish()
    }
}

impl Faults {
    /// The faults of `origin` (their file) for a run at `rate_hz` of the rig `params`.
    pub fn new(file: &FaultFile, origin: &str, params: &Params, rate_hz: f64) -> Result<Self, FaultError> {
        let seed = file.seed;
        if let Some(c) = &file.command {
            let longest_s = c.fixed_delay_ticks(rate_hz) as f64 / rate_hz + c.max_jitter_s();
            within_delay_line("command.delay_ms, delay_ticks or the jitter", longest_s)?;
        }
        let command = file.command.as_ref().map(|c| CommandPath::new(c, rate_hz, seed));
        let mut channels = Vec::new();
        for (name, cfg) in &file.sensors {
            let Some(index) = Channels::NAMES.iter().position(|n| n == name) else {
                return Err(FaultError::Channel { name: name.clone() });
            };
            within_delay_line(&format!("sensors.{name}.delay_ticks"), cfg.delay_ticks(rate_hz) as f64 / rate_hz)?;
            let quantiser = match cfg.quantisation_bits {
                Some(bits) => Some(Quantiser::new(bits, quantisation_range(name, cfg, params)?)),
                None => None,
            };
            channels.push((index, cfg.clone(), quantiser));
        }
        // Its own stream, so that adding a sensor fault leaves the command path's draws alone.
        let sensors = (!channels.is_empty()).then(|| SensorPath::new(channels, rate_hz, seed ^ 0x5E25_0125));
        let stalls = file.stall.iter().map(|s| Window::new(s.at_s, Some(s.at_s + s.duration_s))).collect();
        Ok(Self { file: file.clone(), origin: origin.to_string(), command, sensors, stalls, withheld: 0 })
    }

    /// What the drive does at a tick with no new command.
    pub fn missing(&self) -> Missing {
        self.command.as_ref().map_or(Missing::Hold, CommandPath::missing)
    }

    /// The command path the file injects into (none: commands pass untouched).
    pub fn command_path(&mut self) -> Option<&mut CommandPath> {
        self.command.as_mut()
    }

    /// The readings sent for simulated time `t`.
    #[inline]
    pub fn sensors(&mut self, channels: &Channels, t: f64) -> Channels {
        match &mut self.sensors {
            Some(path) => path.apply(channels, t),
            None => *channels,
        }
    }

    /// Whether the sample of simulated time `t` is withheld from the controller (an input
    /// stall); counts it.
    #[inline]
    pub fn withhold(&mut self, t: f64) -> bool {
        let stalled = self.stalls.iter().any(|w| w.contains(t));
        self.withheld += u64::from(stalled);
        stalled
    }

    /// Samples withheld so far.
    pub fn withheld(&self) -> u64 {
        self.withheld
    }

    /// Which faults are in their window: bit 0 the command path's at simulated time
    /// `t_command`, bit 1 + i channel `Channels::NAMES[i]`'s at `t_sensors` (the times the loop
    /// applies them at). [`fault_name`] names a bit.
    #[inline]
    pub fn windows_open(&self, t_command: f64, t_sensors: f64) -> u32 {
        let command = self.command.as_ref().is_some_and(|c| c.window_open(t_command));
        let sensors = self.sensors.as_ref().map_or(0, |s| s.windows_open(t_sensors));
        u32::from(command) | sensors << 1
    }

    /// The number of the command the path dropped since the last call, if it dropped one.
    #[inline]
    pub fn take_dropped(&mut self) -> Option<u64> {
        self.command.as_mut().and_then(CommandPath::take_dropped)
    }

    /// What was injected.
    pub fn summary(&self) -> FaultSummary {
        FaultSummary {
            scenario: self.origin.clone(),
            seed: self.file.seed,
            applied: serde_json::to_value(&self.file).unwrap_or_default(),
            command: self.command.as_ref().map(CommandPath::counts),
            sensors: self.sensors.as_ref().map(SensorPath::counts).unwrap_or_default(),
            samples_withheld: self.withheld,
        }
    }
}

/// The fault file's section of bit `bit` of [`Faults::windows_open`]: `command` or
/// `sensors.<channel>`.
pub fn fault_name(bit: u32) -> String {
    match bit.checked_sub(1) {
        None => "command".to_string(),
        Some(i) => format!("sensors.{}", Channels::NAMES.get(i as usize).copied().unwrap_or("?")),
    }
}

/// A delay the delay lines can hold ([`file::MAX_DELAY_S`]), or an error naming `field`.
fn within_delay_line(field: &str, delay_s: f64) -> Result<(), FaultError> {
    if delay_s <= file::MAX_DELAY_S {
        return Ok(());
    }
    Err(FaultError::Invalid { field: field.to_string(), rule: "a delay of at most 1 s in all", value: delay_s })
}

/// The quantiser's range of a channel: given, or the sensor's range in the model.
fn quantisation_range(name: &str, cfg: &SensorFaults, params: &Params) -> Result<[f64; 2], FaultError> {
    if let Some(r) = cfg.quantisation_range {
        return Ok(r);
    }
    let s = &params.sensors;
    match name {
        "load_cell_force_n" => Ok([-s.load_cell_range_n, s.load_cell_range_n]),
        "p1_pa" | "p2_pa" => Ok([0.0, s.pressure_range_pa]),
        "resolver_angle_rad" => Ok([0.0, TAU]),
        _ => Err(FaultError::Invalid {
            field: format!("sensors.{name}.quantisation_range"),
            rule: "given for this channel (the model has no range for it)",
            value: f64::NAN,
        }),
    }
}
