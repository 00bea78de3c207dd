//! A fault file: what the plant injects and when, read from a TOML file (tests/README.md,
//! "Injected faults"). Every section is optional; an unknown key, a value out of its range or a channel
//! that does not exist is refused with one line that names it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use bridge::Channels;

use super::FaultError;
use crate::config_file;

/// The longest injected delay (fixed plus jitter), s: the delay line is allocated before the run.
pub const MAX_DELAY_S: f64 = 1.0;

/// What the plant injects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultFile {
    /// Seed of every random draw (drops, jitter, noise, dropouts): the same seed gives the same
    /// faults, and in lock-step the same run, bit for bit.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Faults of the command path (controller to drive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<CommandFaults>,
    /// Faults of the sensor path, by channel name (`load_cell_force_n`, `p1_pa`, ...).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub sensors: BTreeMap<String, SensorFaults>,
    /// Stalls of the controller's input: no sample is sent to it in these spans.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stall: Vec<InputStall>,
}

fn default_seed() -> u64 {
    1
}

impl Default for FaultFile {
    /// Nothing injected, seed 1 (as a file with no keys).
    fn default() -> Self {
        Self { seed: default_seed(), command: None, sensors: BTreeMap::new(), stall: Vec::new() }
    }
}

/// What the drive does at a tick with no new command.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Missing {
    /// Keeps applying the last command (the default, and what the plant always did).
    #[default]
    Hold,
    /// Applies zero torque until a command comes.
    Zero,
}

/// The shape of the jitter drawn on top of the fixed delay.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform in [0, `jitter_ms`].
    #[default]
    Uniform,
    /// Normal with standard deviation `jitter_ms`, the total delay kept within
    /// [0, delay + 4·`jitter_ms`].
    Normal,
}

/// Faults of the command path. Delays are whole ticks (the drive applies a command at a tick):
/// a delay in ms is rounded to the nearest tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CommandFaults {
    /// Added delay, ms.
    pub delay_ms: f64,
    /// Added delay in ticks (instead of `delay_ms`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delay_ticks: Option<u64>,
    /// Jitter on top of the delay, ms (its width or standard deviation, by `jitter_distribution`).
    pub jitter_ms: f64,
    /// `uniform` or `normal`.
    pub jitter_distribution: Distribution,
    /// Jitter drawn from a recorded latency distribution instead: an HdrHistogram percentile
    /// file (`.hgrm`, values in µs, e.g. a round trip recorded on a real network), its path
    /// relative to the fault file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jitter_hgrm: Option<PathBuf>,
    /// Probability that a command is dropped (in the good state of the burst model).
    pub drop: f64,
    /// Burst drops (Gilbert-Elliott): probability per command of entering the bad state.
    pub burst_enter: f64,
    /// Probability per command of leaving the bad state.
    pub burst_exit: f64,
    /// Probability that a command is dropped in the bad state.
    pub burst_loss: f64,
    /// Probability that a command is delivered twice (the copy a tick later).
    pub duplicate: f64,
    /// Probability that a command is delivered a tick late, after the next one.
    pub reorder: f64,
    /// What the drive does at a tick with no new command (dropped, delayed or missed).
    pub missing: Missing,
    /// When these faults start, s of simulated time.
    pub start_s: f64,
    /// When they stop, s of simulated time (none: never).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop_s: Option<f64>,
    /// The jitter distribution of `jitter_hgrm`: (value s, cumulative fraction), read at load.
    #[serde(skip)]
    pub jitter_table: Vec<(f64, f64)>,
}

impl Default for CommandFaults {
    fn default() -> Self {
        Self {
            delay_ms: 0.0,
            delay_ticks: None,
            jitter_ms: 0.0,
            jitter_distribution: Distribution::Uniform,
            jitter_hgrm: None,
            drop: 0.0,
            burst_enter: 0.0,
            burst_exit: 0.5,
            burst_loss: 1.0,
            duplicate: 0.0,
            reorder: 0.0,
            missing: Missing::Hold,
            start_s: 0.0,
            stop_s: None,
            jitter_table: Vec::new(),
        }
    }
}

/// Faults of one sensor channel, applied in this order: delay, bias and drift, noise,
/// saturation at the sensor's range, quantisation, then stuck-at or a dropout. Values are in
/// the channel's unit (N, Pa, rad, m, rad/s, A).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorFaults {
    /// Delay, ms (rounded to whole ticks).
    pub delay_ms: f64,
    /// Delay in ticks (instead of `delay_ms`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delay_ticks: Option<u64>,
    /// Gaussian noise, its standard deviation.
    pub noise: f64,
    /// A constant offset.
    pub bias: f64,
    /// An offset growing from `start_s` on, per second.
    pub drift_per_s: f64,
    /// The reading stays at this value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stuck_at: Option<f64>,
    /// Probability per sample that the reading drops out (reads 0, as a broken wire).
    pub dropout: f64,
    /// Saturation: the reading is clipped to [min, max].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub saturation: Option<[f64; 2]>,
    /// Quantisation to this many bits over `quantisation_range`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quantisation_bits: Option<u32>,
    /// The quantiser's range [min, max] (default: the sensor's range where the model has one:
    /// ±`load_cell_range_n`, 0 to `pressure_range_pa`, 0 to 2π for the resolver).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quantisation_range: Option<[f64; 2]>,
    /// When these faults start, s of simulated time.
    pub start_s: f64,
    /// When they stop, s of simulated time (none: never).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop_s: Option<f64>,
}

/// A span of simulated time in which no sample reaches the controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputStall {
    /// Start, s of simulated time.
    pub at_s: f64,
    /// Length, s.
    pub duration_s: f64,
}

impl FaultFile {
    /// Reads, parses and checks a fault file (and the `.hgrm` file it names, if any).
    pub fn load(path: &Path) -> Result<Self, FaultError> {
        let text = config_file::read(path)?;
        let mut s = Self::from_toml(&text, &path.display().to_string())?;
        if let Some(c) = &mut s.command
            && let Some(hgrm) = &c.jitter_hgrm
        {
            let file = path.parent().unwrap_or(Path::new(".")).join(hgrm);
            let name = file.display().to_string();
            let text = config_file::read(&file)?;
            let table = bridge_runtime::latency::parse_hgrm(&text)
                .map_err(|message| FaultError::Hgrm { path: name, message })?;
            // µs in the file, s here.
            c.jitter_table = table.into_iter().map(|(us, q)| (us * 1e-6, q)).collect();
            // Absolute, so that the file written elsewhere (a run folder) still finds it.
            c.jitter_hgrm = Some(std::path::absolute(&file).unwrap_or(file));
        }
        Ok(s)
    }

    /// Parses and checks TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, FaultError> {
        let s: Self = config_file::parse(text, origin)?;
        s.validate()?;
        Ok(s)
    }

    /// The faults as TOML text.
    pub fn to_toml(&self) -> String {
        // Plain structs of numbers, strings and arrays: serialising cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Whether it injects anything at all.
    pub fn is_empty(&self) -> bool {
        self.command.is_none() && self.sensors.is_empty() && self.stall.is_empty()
    }

    /// Checks every value against its range.
    pub fn validate(&self) -> Result<(), FaultError> {
        if let Some(c) = &self.command {
            c.validate()?;
        }
        for (name, s) in &self.sensors {
            if !Channels::NAMES.contains(&name.as_str()) {
                return Err(FaultError::Channel { name: name.clone() });
            }
            s.validate(name)?;
        }
        // The plant scans the stalls every tick.
        check("stall".into(), self.stall.len() as f64, self.stall.len() <= MAX_STALLS, "at most 64 entries")?;
        for (i, st) in self.stall.iter().enumerate() {
            let field = |f: &str| format!("stall[{i}].{f}");
            check(field("at_s"), st.at_s, non_negative(st.at_s), "zero or positive")?;
            check(field("duration_s"), st.duration_s, positive(st.duration_s), "positive and finite")?;
        }
        Ok(())
    }
}

/// The most `[[stall]]` entries a fault file holds.
pub const MAX_STALLS: usize = 64;

impl CommandFaults {
    fn validate(&self) -> Result<(), FaultError> {
        let f = |name: &str| format!("command.{name}");
        check(f("delay_ms"), self.delay_ms, non_negative(self.delay_ms), "zero or positive")?;
        check(f("jitter_ms"), self.jitter_ms, non_negative(self.jitter_ms), "zero or positive")?;
        if self.delay_ticks.is_some() && self.delay_ms != 0.0 {
            return Err(FaultError::Both { section: "command".into(), first: "delay_ms", second: "delay_ticks" });
        }
        if self.jitter_hgrm.is_some() && self.jitter_ms != 0.0 {
            return Err(FaultError::Both { section: "command".into(), first: "jitter_ms", second: "jitter_hgrm" });
        }
        let longest = self.delay_ms + 4.0 * self.jitter_ms;
        check(f("delay_ms"), longest, longest * 1e-3 <= MAX_DELAY_S, "with 4 x jitter_ms at most 1000 ms")?;
        for (name, p) in [
            ("drop", self.drop),
            ("burst_enter", self.burst_enter),
            ("burst_loss", self.burst_loss),
            ("duplicate", self.duplicate),
            ("reorder", self.reorder),
        ] {
            check(f(name), p, probability(p), "a probability within [0, 1]")?;
        }
        let exit_ok = self.burst_exit > 0.0 && self.burst_exit <= 1.0;
        check(f("burst_exit"), self.burst_exit, exit_ok, "a probability within (0, 1]")?;
        window("command", self.start_s, self.stop_s)
    }

    /// The fixed delay, ticks at `rate_hz`.
    pub fn fixed_delay_ticks(&self, rate_hz: f64) -> u64 {
        self.delay_ticks.unwrap_or((self.delay_ms * 1e-3 * rate_hz).round() as u64)
    }

    /// The longest delay the jitter can add, s.
    pub fn max_jitter_s(&self) -> f64 {
        match self.jitter_table.last() {
            Some(&(v, _)) => v,
            None if self.jitter_distribution == Distribution::Normal => 4.0 * self.jitter_ms * 1e-3,
            None => self.jitter_ms * 1e-3,
        }
    }
}

impl SensorFaults {
    fn validate(&self, channel: &str) -> Result<(), FaultError> {
        let f = |name: &str| format!("sensors.{channel}.{name}");
        check(f("delay_ms"), self.delay_ms, non_negative(self.delay_ms), "zero or positive")?;
        check(f("delay_ms"), self.delay_ms, self.delay_ms * 1e-3 <= MAX_DELAY_S, "at most 1000 ms")?;
        if self.delay_ticks.is_some() && self.delay_ms != 0.0 {
            let section = format!("sensors.{channel}");
            return Err(FaultError::Both { section, first: "delay_ms", second: "delay_ticks" });
        }
        check(f("noise"), self.noise, non_negative(self.noise), "zero or positive")?;
        check(f("bias"), self.bias, self.bias.is_finite(), "finite")?;
        check(f("drift_per_s"), self.drift_per_s, self.drift_per_s.is_finite(), "finite")?;
        if let Some(v) = self.stuck_at {
            check(f("stuck_at"), v, v.is_finite(), "finite")?;
        }
        check(f("dropout"), self.dropout, probability(self.dropout), "a probability within [0, 1]")?;
        for (name, range) in [("saturation", self.saturation), ("quantisation_range", self.quantisation_range)] {
            if let Some([lo, hi]) = range {
                let width = hi - lo;
                check(
                    f(name),
                    width,
                    width.is_finite() && width > 0.0,
                    "[min, max] with min < max, finite and its width too",
                )?;
            }
        }
        if let Some(bits) = self.quantisation_bits {
            check(f("quantisation_bits"), f64::from(bits), (1..=32).contains(&bits), "within 1 to 32")?;
        }
        window(&format!("sensors.{channel}"), self.start_s, self.stop_s)
    }

    /// The delay, ticks at `rate_hz`.
    pub fn delay_ticks(&self, rate_hz: f64) -> u64 {
        self.delay_ticks.unwrap_or((self.delay_ms * 1e-3 * rate_hz).round() as u64)
    }
}

fn window(section: &str, start_s: f64, stop_s: Option<f64>) -> Result<(), FaultError> {
    check(format!("{section}.start_s"), start_s, non_negative(start_s), "zero or positive")?;
    match stop_s {
        Some(stop) => check(format!("{section}.stop_s"), stop, stop.is_finite() && stop > start_s, "after start_s"),
        None => Ok(()),
    }
}

fn check(field: String, value: f64, ok: bool, rule: &'static str) -> Result<(), FaultError> {
    if ok { Ok(()) } else { Err(FaultError::Invalid { field, rule, value }) }
}

fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn non_negative(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

fn probability(p: f64) -> bool {
    (0.0..=1.0).contains(&p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_misspelt_key_is_refused_naming_it_and_its_line() {
        let e = FaultFile::from_toml("seed = 3\n[command]\ndelay_ms = 2\ndorp = 0.01\n", "s.toml").unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("s.toml:4:") && text.contains("dorp") && !text.contains('\n'), "{text}");
        let e = FaultFile::from_toml("[sensors.load_cell]\nnoise = 1\n", "s.toml").unwrap_err();
        assert!(e.to_string().contains("load_cell"), "{e}");
        let e = FaultFile::from_toml("[command]\ndrop = 1.5\n", "s.toml").unwrap_err();
        assert!(e.to_string().contains("command.drop"), "{e}");
    }

    #[test]
    fn a_scenario_round_trips_through_toml() {
        let text = "seed = 9\n[command]\ndelay_ms = 4.5\ndrop = 0.01\nmissing = \"zero\"\n\
                    [sensors.load_cell_force_n]\nquantisation_bits = 12\nsaturation = [-5000.0, 5000.0]\n\
                    [[stall]]\nat_s = 1.0\nduration_s = 0.2\n";
        let s = FaultFile::from_toml(text, "s.toml").unwrap();
        assert_eq!(s.command.as_ref().unwrap().fixed_delay_ticks(10_000.0), 45);
        assert_eq!(FaultFile::from_toml(&s.to_toml(), "again").unwrap(), s);
    }
}
