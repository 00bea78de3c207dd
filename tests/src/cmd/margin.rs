//! `hil margin`: the sweep, its table printed and its report written.

use std::path::PathBuf;

use anyhow::{Result, anyhow};
use bridge_runtime::cli::{
    Values, bad_input, excitation_hz, fraction_or_zero, fraction_or_zero_values, non_negative_values, positive,
    tick_rate_hz,
};
use clap::ValueEnum;
use controller::Mode;
use controller::cli::{ModeArgs, ModeName};
use plant::faults::{Distribution, FaultFile};

use crate::launch;
use crate::margin::{self, Dimension, MarginReport, MarginSpec};
use crate::session::ControllerSpec;

/// The shape of `hil margin --jitter-ms`'s jitter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum JitterShape {
    /// Uniform in [0, value].
    Uniform,
    /// Normal, the value its standard deviation.
    Normal,
}

/// `hil margin`: give exactly one of --delay-ms, --jitter-ms, --drop, --noise.
#[derive(clap::Args)]
pub struct MarginArgs {
    /// Sweep an added command delay over these values, ms (a list, a range START:STOP:STEP, or
    /// both).
    #[arg(long, value_parser = non_negative_values)]
    pub delay_ms: Option<Values>,
    /// Sweep command jitter over these values, ms (its width or standard deviation).
    #[arg(long, value_parser = non_negative_values)]
    pub jitter_ms: Option<Values>,
    /// --jitter-ms: its shape.
    #[arg(long, value_enum, default_value_t = JitterShape::Uniform)]
    pub jitter_distribution: JitterShape,
    /// Sweep the probability that a command is dropped over these values.
    #[arg(long, value_parser = fraction_or_zero_values)]
    pub drop: Option<Values>,
    /// Sweep gaussian noise on --channel over these standard deviations (its unit: N, Pa, ...).
    #[arg(long, value_parser = non_negative_values)]
    pub noise: Option<Values>,
    /// --noise: the sensor channel.
    #[arg(long, default_value = "load_cell_force_n")]
    pub channel: String,
    /// Faults held fixed beside the swept one (a fault file).
    #[arg(long)]
    pub faults: Option<PathBuf>,
    /// Excitation frequency, Hz.
    #[arg(long, default_value_t = 20.0, value_parser = excitation_hz)]
    pub freq_hz: f64,
    /// Excitation amplitude, mm.
    #[arg(long, default_value_t = 0.18, value_parser = positive)]
    pub amplitude_mm: f64,
    /// Tick rate, Hz (1000 to 100000).
    #[arg(long, default_value_t = 10_000.0, value_parser = tick_rate_hz)]
    pub rate_hz: f64,
    /// On the clock instead of in lock-step.
    #[arg(long)]
    pub realtime: bool,
    /// Length of each run, periods of the excitation (300: 15 s at 20 Hz).
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u32).range(10..=100_000))]
    pub periods: u32,
    /// The run's figures are those of its last this many periods.
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub measure_periods: u32,
    /// Converged: the force's fundamental over the measured periods is below this fraction of
    /// the spring alone's (k·X).
    #[arg(long, default_value_t = 0.01, value_parser = fraction_or_zero)]
    pub threshold: f64,
    /// The controller's mode and numbers (default: adaptive), e.g. --identification 0 to hold
    /// its secondary-path estimate at the model's.
    #[command(flatten)]
    pub controller: ModeArgs,
    /// A TOML parameter file for the plant.
    #[arg(long)]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub sweep: super::SweepFlags,
}

/// Runs the sweep; exits 2 on bad flags or a bad fault file before any run.
pub fn main(a: &MarginArgs) -> Result<()> {
    let (dimension, values) = dimension(a)?;
    let params = match &a.config {
        Some(p) => plant::Params::load(p).map_err(bad_input)?,
        None => plant::Params::table3(),
    };
    let base = match &a.faults {
        Some(p) => FaultFile::load(p).map_err(bad_input)?,
        None => FaultFile::default(),
    };
    if a.freq_hz * 2.0 >= a.rate_hz {
        return Err(bad_input(anyhow!("--freq-hz must be below half of --rate-hz")));
    }
    if a.measure_periods >= a.periods {
        return Err(bad_input(anyhow!("--measure-periods must be below --periods")));
    }
    let mode = a.controller.mode(ModeName::Adaptive, a.freq_hz).map_err(bad_input)?;
    let (controller, name) = under_test(a, &mode)?;
    check_values(&dimension, &values, &base, &params, a.rate_hz)?;
    let dir = match &a.sweep.out {
        Some(d) => d.clone(),
        None => launch::fresh_run_dir(std::path::Path::new("runs"), "margin-")?,
    };
    let spec = MarginSpec {
        dimension: dimension.clone(),
        values,
        base,
        freq_hz: a.freq_hz,
        amplitude_mm: a.amplitude_mm,
        rate_hz: a.rate_hz,
        realtime: a.realtime,
        wait: a.sweep.wait,
        periods: a.periods,
        measure_periods: a.measure_periods,
        threshold: a.threshold,
        controller,
        config: a.config.clone(),
        dir: dir.clone(),
    };
    let theory = match (&dimension, &mode, a.sweep.under_test.is_ours()) {
        (Dimension::DelayMs, Mode::Adaptive(cfg), true) => {
            margin::delay_theory(&params, cfg, a.freq_hz, a.amplitude_mm * 1e-3, a.rate_hz)
        }
        _ => None,
    };
    let points = margin::sweep(&spec, &params)?;
    let (found, beyond) = margin::margin(&points);
    let report = MarginReport {
        dimension: dimension.name().to_string(),
        channel: match &dimension {
            Dimension::Noise(c) => Some(c.clone()),
            _ => None,
        },
        freq_hz: a.freq_hz,
        amplitude_mm: a.amplitude_mm,
        rate_hz: a.rate_hz,
        lockstep: !a.realtime,
        threshold: a.threshold,
        run_s: margin::run_s(&spec),
        controller: name,
        margin: found,
        margin_beyond_sweep: beyond,
        theory,
        points,
    };
    print(&report);
    let path = dir.join("margin.json");
    bridge_runtime::files::write_json(&path, &report)?;
    if let Some(p) = &a.sweep.json {
        bridge_runtime::files::write_json(p, &report)?;
    }
    println!("results: {}", path.display());
    Ok(())
}

/// The controller under test and its name in the report: the user's command or FMU (its
/// runner's command line), or ours in `mode` (named by its command line).
fn under_test(a: &MarginArgs, mode: &Mode) -> Result<(ControllerSpec, String)> {
    let args = ModeArgs::from_mode(mode);
    let ours = ControllerSpec::Ours { mode: args.clone(), cpu: None };
    Ok(match a.sweep.under_test.controller(None)? {
        Some(ControllerSpec::Command(cmd)) => (ControllerSpec::Command(cmd.clone()), cmd),
        Some(ControllerSpec::Fmu { fmu, options, cpu }) => {
            let name =
                format!("controller run --fmu {} {}", fmu.display(), bridge_runtime::cli::to_args(&options)?.join(" "));
            (ControllerSpec::Fmu { fmu, options, cpu }, name.trim_end().to_string())
        }
        Some(ControllerSpec::Ours { .. }) | None => (ours, format!("controller run {}", args.to_args()?.join(" "))),
    })
}

/// Each value's faults load as the plant will load them.
fn check_values(d: &Dimension, values: &[f64], base: &FaultFile, params: &plant::Params, rate_hz: f64) -> Result<()> {
    for &v in values {
        let s = d.apply(base, v);
        FaultFile::from_toml(&s.to_toml(), "the swept faults").map_err(bad_input)?;
        plant::faults::Faults::new(&s, "the swept faults", params, rate_hz).map_err(bad_input)?;
    }
    Ok(())
}

/// The one dimension given, and its values.
fn dimension(a: &MarginArgs) -> Result<(Dimension, Vec<f64>)> {
    let shape = match a.jitter_distribution {
        JitterShape::Uniform => Distribution::Uniform,
        JitterShape::Normal => Distribution::Normal,
    };
    if !bridge::Channels::NAMES.contains(&a.channel.as_str()) {
        let names = bridge::Channels::NAMES.join(", ");
        return Err(bad_input(anyhow!("--channel {}: no such channel (one of {names})", a.channel)));
    }
    let given: Vec<(Dimension, &Values)> = [
        (Dimension::DelayMs, &a.delay_ms),
        (Dimension::JitterMs(shape), &a.jitter_ms),
        (Dimension::Drop, &a.drop),
        (Dimension::Noise(a.channel.clone()), &a.noise),
    ]
    .into_iter()
    .filter_map(|(d, v)| Some((d, v.as_ref()?)))
    .collect();
    match given.as_slice() {
        [(d, v)] => Ok((d.clone(), v.to_vec())),
        _ => Err(bad_input(anyhow!("give exactly one of --delay-ms, --jitter-ms, --drop, --noise (a list of values)"))),
    }
}

fn print(r: &MarginReport) {
    let how = if r.lockstep { "lock-step" } else { "real time" };
    let what = match &r.channel {
        Some(c) => format!("{} on {c}", r.dimension),
        None => r.dimension.clone(),
    };
    println!(
        "margin: {what} at {} Hz, {} mm, {} Hz ticks, {how}, {:.1} s a run; converged: fundamental below {} % of k·X",
        r.freq_hz,
        r.amplitude_mm,
        r.rate_hz,
        r.run_s,
        100.0 * r.threshold
    );
    println!("  controller: {}", r.controller);
    println!(
        "  {:>10}  {:>9}  {:>13}  {:>9}  {:>10}  {:>9}",
        r.dimension, "RMS red.", "fund. red.", "converged", "converge s", "peak N·m"
    );
    for p in &r.points {
        let at = p.converge_s.map_or("never".to_string(), |s| format!("{s:.2}"));
        println!(
            "  {:>10}  {:>8.2}x  {:>12.1}x  {:>9}  {:>10}  {:>9.3}",
            p.value,
            p.rms_reduction,
            p.fundamental_reduction,
            if p.converged { "yes" } else { "NO" },
            at,
            p.peak_torque_nm
        );
    }
    match (r.margin, r.margin_beyond_sweep) {
        (Some(m), false) => println!("  margin: {} = {m} (the next value does not converge)", r.dimension),
        (Some(m), true) => println!("  margin: beyond the sweep (every value converged, up to {m})"),
        (None, _) => println!("  margin: none (the first value does not converge)"),
    }
    if let Some(t) = &r.theory {
        println!(
            "  theory (Ĝ held): G/Ĝ = {:.3} at {:+.1}°, μ = {}: converges while 360·f·τ < {:+.1}° + acos(μ·ρ/2) = {:.1}°, i.e. τ < {:.2} ms",
            t.ratio,
            t.phase_error_deg,
            t.gain,
            t.phase_error_deg,
            t.phase_error_deg + t.limit_deg,
            t.margin_ms
        );
    }
}
