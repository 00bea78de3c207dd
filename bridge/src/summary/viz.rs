//! viz's summary (`viz.json`): what the view received, lost and drew.

use serde::{Deserialize, Serialize};

/// What `viz` writes: what the live view received and did.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct VizSummary {
    /// Sensor samples received.
    pub samples_received: u64,
    /// Samples lost (gaps in the sequence: the view fell behind, the loop did not wait).
    pub samples_lost: u64,
    /// Samples sent before the view joined a run.
    pub samples_before_join: u64,
    /// Samples that repeated the last one's number (drawn once).
    #[serde(default)]
    pub samples_duplicate: u64,
    /// Samples with a flag bit this build does not know (not drawn).
    #[serde(default)]
    pub samples_rejected: u64,
    /// Samples folded into display buckets (decimated mode): drawn as min/max, not lost.
    pub samples_decimated: u64,
    /// Rows logged per channel.
    pub rows_logged: u64,
    /// Commands received.
    pub commands_received: u64,
    /// Commands lost (gaps in their sequence: the view fell behind).
    pub commands_lost: u64,
    /// Commands that repeated the last one's number.
    #[serde(default)]
    pub commands_duplicate: u64,
    /// Deadline misses flagged in the samples received.
    pub deadline_misses_seen: u64,
    /// Runs of the plant seen.
    pub plant_runs: u64,
    /// Whether every sample was logged (full rate) or decimated.
    pub full_rate: bool,
    /// Display rate of the decimated view, Hz of simulated time.
    pub display_hz: f64,
    /// Wakes that landed in the loop's idle gap.
    pub gap_wakes: u64,
    /// Wakes that came too late for their gap and waited for the next one.
    pub late_wakes: u64,
    /// Wakes without a usable gap (no schedule known yet, lock-step, or a period too short).
    pub ungapped_wakes: u64,
    /// Wakes whose work ran past the end of their gap.
    pub overran_wakes: u64,
    /// The longest work of one wake, µs.
    pub longest_wake_us: f64,
    /// Live parameter changes announced by the loop's owners and marked on the timeline.
    #[serde(default)]
    pub parameter_changes: u64,
}

impl VizSummary {
    /// The counts in one line.
    pub fn line(&self) -> String {
        format!(
            "viz: {} samples received, {} lost, {} before joining, {} duplicate, {} rejected, {} decimated into {} rows; {} commands received, {} lost, {} duplicate; {} deadline misses seen; {} wakes in the loop's gap, {} late, {} without a gap, {} overran (longest {:.0} µs)",
            self.samples_received,
            self.samples_lost,
            self.samples_before_join,
            self.samples_duplicate,
            self.samples_rejected,
            self.samples_decimated,
            self.rows_logged,
            self.commands_received,
            self.commands_lost,
            self.commands_duplicate,
            self.deadline_misses_seen,
            self.gap_wakes,
            self.late_wakes,
            self.ungapped_wakes,
            self.overran_wakes,
            self.longest_wake_us
        )
    }
}
