//! `hil stress`: its flags checked, the report printed and written.

use anyhow::Result;
use bridge_runtime::cli::{bad_input, duration_s, positive, tick_rate_hz};
use clap::ValueEnum;

use crate::spec::{LoopTransport, Placement};
use crate::stress::{self, StressSpec, VIZ_SETTLE_S};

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
    #[command(flatten)]
    #[allow(missing_docs)]
    pub sweep: super::SweepFlags,
}

/// Runs it.
pub fn main(a: &StressArgs) -> Result<()> {
    if a.viz_window_s < 2.0 * VIZ_SETTLE_S {
        let m = format!("--window-s must be at least {} s, got {}", 2.0 * VIZ_SETTLE_S, a.viz_window_s);
        return Err(bad_input(anyhow::anyhow!(m)));
    }
    crate::launch::in_run_dir(a.sweep.out.as_deref(), "stress-", |dir| run(a, dir))
}

fn run(a: &StressArgs, dir: std::path::PathBuf) -> Result<()> {
    let spec = StressSpec {
        rates: a.rates.clone(),
        local: a.transport.contains(&LoopTransport::Local),
        zenoh: a.transport.contains(&LoopTransport::Zenoh),
        duration_s: a.duration_s,
        wait: a.sweep.wait,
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
        no_pin: a.placement.no_pin,
        repeat: a.repeat as usize,
        dir,
        under_test: a.sweep.under_test.clone(),
    };
    let report = stress::stress(&spec)?;
    stress::print(&report);
    let path = spec.dir.join("stress.json");
    bridge_runtime::files::write_json(&path, &report)?;
    if let Some(p) = &a.sweep.json {
        bridge_runtime::files::write_json(p, &report)?;
    }
    println!("report: {}", path.display());
    Ok(())
}
