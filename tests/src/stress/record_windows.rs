//! What recording costs the loop: one run per rate recorded in every other window (`plant run
//! --record-windows-s`), compared window against window from the plant's tick log, the method
//! of [`super::viz_windows`].

use anyhow::Result;
use serde::Serialize;

use super::StressSpec;
use super::statistics::{WindowedEffect, compare, split_ticks};
use super::trials::bridge_spec;
use super::viz_windows::{VIZ_SETTLE_S, tick_log};
use crate::session;

/// The loop recording (`--record`) against not, in one run ([`WindowedEffect`]).
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct RecordEffect {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// The windows compared.
    #[serde(flatten)]
    pub windows: WindowedEffect,
    /// Samples the recording holds (its recorded windows').
    pub recorded_samples: u64,
    /// Commands it holds.
    pub recorded_commands: u64,
    /// Entries the recorder's queue could not take (counted, not recorded).
    pub recording_lost: u64,
    /// Samples and commands of the paused windows (not recorded on purpose).
    pub recording_paused: u64,
    /// The recorder thread's CPU time over the run, s (the plant's `recording.writer_cpu_s`).
    pub recorder_cpu_s: Option<f64>,
}

/// Runs the loop once, recorded in every other window, and compares the windows.
pub fn measure_record_effect(rate_hz: f64, spec: &StressSpec) -> Result<RecordEffect> {
    let windows = spec.viz_windows.max(4);
    let mut run = bridge_spec(rate_hz, spec, false, false, &format!("{rate_hz}-record-windows"))?;
    (run.duration_s, run.tick_log) = (windows as f64 * spec.viz_window_s, true);
    run.record = Some(spec.dir.join(format!("record-windows-{rate_hz}.mcap")));
    let mut launch = run.prepare()?.launch;
    launch.plant.record_windows_s = Some(spec.viz_window_s);
    let summary = session::start(&launch)?.finish()?;
    if !summary.accounting.accounted {
        anyhow::bail!("the recorded run does not account for every sample; see {}", summary.dir);
    }
    let (Some(first), Some(period), Some(rec)) =
        (summary.plant.first_tick_ns, summary.plant.period_ns, summary.plant.recording.as_ref())
    else {
        anyhow::bail!("the plant reported no schedule or no recording; see {}", summary.dir);
    };
    if let Some(e) = &rec.error {
        anyhow::bail!("the recording failed: {e}; see {}", summary.dir);
    }
    // The plant's windows are of whole ticks from tick 0, the first one paused.
    let window_ticks = ((spec.viz_window_s * rate_hz).round() as u64).max(1);
    let settle_ns = (VIZ_SETTLE_S * 1e9) as u64;
    let spans: Vec<(bool, u64, u64)> = (0..windows as u64)
        .map(|w| {
            let begin = first + w * window_ticks * period;
            (w % 2 == 1, begin + settle_ns, begin + window_ticks * period)
        })
        .collect();
    let (off, on) = split_ticks(&tick_log(&launch.dir)?, first, period, &spans);
    Ok(RecordEffect {
        rate_hz,
        windows: compare(rate_hz, "record", spec.viz_window_s, &off, &on),
        recorded_samples: rec.samples,
        recorded_commands: rec.commands,
        recording_lost: rec.lost,
        recording_paused: rec.paused,
        recorder_cpu_s: rec.writer_cpu_s,
    })
}
