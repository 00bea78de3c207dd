//! What viz costs the loop: one run per rate with viz attached and detached in alternating
//! windows, compared window against window from the plant's tick log.

use std::time::Duration;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use bridge::summary::VizSummary;
use serde::Serialize;

use super::StressSpec;
use super::statistics::{WindowedEffect, compare, split_ticks};
use super::trials::bridge_spec;
use crate::launch::{self, Proc};
use crate::session;

/// The loop with viz attached against detached, in one run ([`WindowedEffect`]).
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct VizEffect {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// viz's priority.
    pub viz_priority: String,
    /// The windows compared.
    #[serde(flatten)]
    pub windows: WindowedEffect,
    /// Samples viz received, over its attached windows.
    pub viz_samples_received: u64,
    /// Samples viz lost (fell behind), over its attached windows.
    pub viz_samples_lost: u64,
}

/// Ticks within this long after viz (or the recording) is attached or detached are not counted.
pub const VIZ_SETTLE_S: f64 = 1.0;

/// Runs the loop once with viz attached in every other window, and compares the windows.
pub fn measure_viz_effect(rate_hz: f64, spec: &StressSpec) -> Result<VizEffect> {
    let windows = spec.viz_windows.max(4);
    let tag = format!("{rate_hz}-viz-windows");
    let mut run = bridge_spec(rate_hz, spec, false, false, &tag)?;
    (run.duration_s, run.tick_log) = (windows as f64 * spec.viz_window_s + 2.0, true);
    let run_spec = run.prepare()?.launch;
    let namespace = run_spec.namespace().clone();
    let mut running = session::start(&run_spec)?;
    // The windows start once the controller has subscribed (and the plant's clock with it).
    let probe = bridge::service::SubscriberProbe::new(&namespace)?;
    let since = std::time::Instant::now();
    while probe.sensor_subscribers()? == 0 {
        if since.elapsed() > Duration::from_secs(20) || !running.plant_running() {
            anyhow::bail!("the run for viz windows did not start; see {}", run_spec.dir.display());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(500));
    let (spans, viz_summaries) = alternate(spec, windows, &run_spec.dir, &namespace, &probe)?;
    let summary = running.finish()?;
    if !summary.accounting.accounted {
        anyhow::bail!("the run with viz windows does not account for every sample; see {}", summary.dir);
    }
    let (Some(first), Some(period)) = (summary.plant.first_tick_ns, summary.plant.period_ns) else {
        anyhow::bail!("the plant reported no schedule; see {}", summary.dir);
    };
    let ticks = tick_log(&run_spec.dir)?;
    let (off, on) = split_ticks(&ticks, first, period, &spans);
    let mut effect = VizEffect {
        rate_hz,
        viz_priority: spec.viz_priority.name().to_string(),
        windows: compare(rate_hz, "viz", spec.viz_window_s, &off, &on),
        viz_samples_received: 0,
        viz_samples_lost: 0,
    };
    for path in &viz_summaries {
        let v: VizSummary = bridge_runtime::files::read_json(path)?;
        effect.viz_samples_received += v.samples_received;
        effect.viz_samples_lost = effect.viz_samples_lost.saturating_add(v.samples_lost);
    }
    Ok(effect)
}

/// The plant's tick log of the run in `dir`.
pub(super) fn tick_log(dir: &Path) -> Result<Vec<u32>> {
    let path = dir.join(plant::realtime::TICK_LOG);
    let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    Ok(bytes.chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
}

/// (viz attached, first counted ns, end ns) of each window.
type Spans = Vec<(bool, u64, u64)>;

/// Attaches viz in every other window and detaches it in the others: returns (attached, first
/// counted ns, end ns) per window, CLOCK_MONOTONIC like the plant's ticks, and viz's summaries.
fn alternate(
    spec: &StressSpec,
    windows: usize,
    dir: &Path,
    namespace: &bridge::Namespace,
    probe: &bridge::service::SubscriberProbe,
) -> Result<(Spans, Vec<PathBuf>)> {
    let window_ns = (spec.viz_window_s * 1e9) as u64;
    let settle_ns = (VIZ_SETTLE_S * 1e9) as u64;
    let mut spans: Spans = Vec::new();
    let mut viz: Option<Proc> = None;
    let mut viz_summaries = Vec::new();
    let start = bridge::clock::now_ns();
    for w in 0..windows {
        let begin = start + w as u64 * window_ns;
        bridge::clock::sleep_until_ns(begin);
        let attached = w % 2 == 1;
        if attached {
            let summary = dir.join(format!("viz-{w}.json"));
            viz = Some(attach(spec, dir, namespace, w, &summary)?);
            viz_summaries.push(summary);
            // Attached means subscribed (the controller is the other subscriber).
            while probe.sensor_subscribers()? < 2 && bridge::clock::now_ns() < begin + window_ns {
                std::thread::sleep(Duration::from_millis(5));
            }
        } else if let Some(v) = viz.take() {
            stop_viz(v, dir)?;
        }
        // Counted from the settling time after the switch (or after a slow viz exit).
        let counted = (bridge::clock::now_ns().max(begin)) + settle_ns;
        spans.push((attached, counted, begin + window_ns));
    }
    bridge::clock::sleep_until_ns(start + windows as u64 * window_ns);
    if let Some(v) = viz.take() {
        stop_viz(v, dir)?;
    }
    Ok((spans, viz_summaries))
}

/// Starts viz for window `w`, recording to a file.
fn attach(spec: &StressSpec, dir: &Path, namespace: &bridge::Namespace, w: usize, summary: &Path) -> Result<Proc> {
    let mut v = bridge_runtime::cli::viz::LiveArgs::defaults()?;
    (v.namespace, v.priority, v.cpu) = (namespace.clone(), spec.viz_priority, spec.viz_cpu);
    (v.sink.save, v.summary) = (Some(dir.join(format!("viz-{w}.rrd"))), Some(summary.to_path_buf()));
    v.domain.domain = bridge::service::domain().clone();
    Proc::spawn("viz", &launch::binary("viz")?, &v.to_args()?, &dir.join(format!("viz-{w}.log")))
}

/// Detaches viz: SIGTERM, and it must exit cleanly (its summary and recording written).
fn stop_viz(mut viz: Proc, dir: &Path) -> Result<()> {
    let status = viz.stop(Duration::from_secs(20))?;
    if !status.success() {
        anyhow::bail!("viz failed ({status}); see {}", dir.display());
    }
    Ok(())
}
