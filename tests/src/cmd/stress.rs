//! `hil stress`: its flags checked, the report printed and written.

use anyhow::Result;
use bridge_runtime::cli::bad_input;

use crate::cli::{Load, LoopTransport, StressArgs};
use crate::stress::{self, StressSpec, VIZ_SETTLE_S};

/// Runs it.
pub fn main(a: &StressArgs) -> Result<()> {
    if a.viz_window_s < 2.0 * VIZ_SETTLE_S {
        let m = format!("--window-s must be at least {} s, got {}", 2.0 * VIZ_SETTLE_S, a.viz_window_s);
        return Err(bad_input(anyhow::anyhow!(m)));
    }
    crate::launch::in_run_dir(a.out.as_deref(), "stress-", |dir| run(a, dir))
}

fn run(a: &StressArgs, dir: std::path::PathBuf) -> Result<()> {
    let spec = StressSpec {
        rates: a.rates.clone(),
        local: a.transport.contains(&LoopTransport::Local),
        zenoh: a.transport.contains(&LoopTransport::Zenoh),
        duration_s: a.duration_s,
        wait: a.wait,
        baseline: a.baseline,
        load_cpu: a.load == Load::Cpu,
        with_viz: a.viz,
        with_record: a.record,
        viz_windows: a.viz_windows as usize,
        viz_window_s: a.viz_window_s,
        viz_priority: a.placement.viz_priority,
        plant_cpu: a.placement.plant_cpu,
        controller_cpu: a.placement.controller_cpu,
        viz_cpu: a.placement.viz_cpu,
        repeat: a.repeat as usize,
        dir,
        under_test: a.under_test.clone(),
    };
    let report = stress::stress(&spec)?;
    stress::print(&report);
    let path = spec.dir.join("stress.json");
    bridge_runtime::files::write_json(&path, &report)?;
    if let Some(p) = &a.json {
        bridge_runtime::files::write_json(p, &report)?;
    }
    println!("report: {}", path.display());
    Ok(())
}
