//! The excitation's flags, one definition for `plant run` ([`super::RunArgs`]) and for the run
//! spec `hil run` builds (flattened into both, so their keys stay at the top level).

use std::path::PathBuf;

use anyhow::Result;
use bridge_runtime::cli::{bad_input, excitation_hz, non_negative, time_s};

use crate::Excitation;

/// A sine of `--freq-hz` and `--amplitude-mm`, stepped once (`--step-to-hz` at `--step-at-s`)
/// or changed as a timeline file says (`--timeline`).
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct ExcitationArgs {
    /// Excitation frequency, Hz (x = X·sin(2πft)).
    #[arg(long, default_value_t = 20.0, value_parser = excitation_hz)]
    pub freq_hz: f64,
    /// Excitation amplitude X, mm.
    #[arg(long, default_value_t = 0.18, value_parser = non_negative)]
    pub amplitude_mm: f64,
    /// Step the excitation frequency to this value (phase-continuous), Hz.
    #[arg(long, requires = "step_at_s", value_parser = excitation_hz)]
    #[serde(default)]
    pub step_to_hz: Option<f64>,
    /// When the frequency steps, s of simulated time.
    #[arg(long, requires = "step_to_hz", value_parser = time_s)]
    #[serde(default)]
    pub step_at_s: Option<f64>,
    /// A TOML timeline of the excitation: `[[change]]` tables with `at_s` and a new `freq_hz`
    /// and/or `amplitude_mm`, at once or over `ramp_s`; each from a tick boundary.
    #[arg(long, conflicts_with = "step_to_hz")]
    #[serde(default)]
    pub timeline: Option<PathBuf>,
}

impl ExcitationArgs {
    /// The excitation these flags ask for on ticks of `rate_hz` (a timeline file is read and
    /// checked here: bad input).
    pub fn excitation(&self, rate_hz: f64) -> Result<Excitation> {
        let amplitude_m = self.amplitude_mm * 1e-3;
        if let Some(path) = &self.timeline {
            let file = crate::timeline::TimelineFile::load(path).map_err(bad_input)?;
            let segments =
                crate::timeline::build(self.freq_hz, amplitude_m, &file.change, 1.0 / rate_hz).map_err(bad_input)?;
            let names = file.change.into_iter().map(|c| c.name).collect();
            return Ok(Excitation::Timeline { segments, names });
        }
        Ok(match (self.step_to_hz, self.step_at_s) {
            (Some(then_hz), Some(at_s)) => Excitation::SineStep { amplitude_m, freq_hz: self.freq_hz, then_hz, at_s },
            _ => Excitation::Sine { amplitude_m, freq_hz: self.freq_hz },
        })
    }
}
