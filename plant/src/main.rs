//! `plant`: the Resonant EHA rig. `params`, `linear` and `simulate` work in process.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};

use bridge::pacing::WaitMode;
use plant::Params;
use plant::linear::LinearParams;
use plant::run::RunConfig;
use plant::sim::{self, SimSpec};

#[derive(Parser)]
#[command(name = "plant", version, about = "The Resonant EHA rig: its model, linear analysis and simulation")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the rig in real time behind the bridge: it owns the clock and waits for a controller.
    Run(Box<RunArgs>),
    /// Show or check a parameter set.
    Params {
        /// Print the parameter set as TOML (the defaults, or --config after loading).
        #[arg(long)]
        print: bool,
        /// A TOML parameter file; missing fields take the Table 3 defaults.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// The linear analysis of Section 2 (eqs 1-14) and the Bode data of eqs 6-11.
    Linear {
        /// Which parameter table: 1 (the example of Section 2.3) or 3 (the prototype).
        #[arg(long, default_value = "3")]
        table: Table,
        /// A TOML parameter file (its linear part is analysed; overrides --table).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Frequency of the loss-free torque figure, Hz.
        #[arg(long, default_value_t = 20.0)]
        freq_hz: f64,
        /// Displacement amplitude of the loss-free torque figure, mm.
        #[arg(long, default_value_t = 0.18)]
        amplitude_mm: f64,
        /// Write the whole report (with Bode data) as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Simulate one operating point in process: x = X·sin(2πft), T = T0 + Ta·sin(2πft + φ).
    Simulate {
        /// Excitation frequency f, Hz.
        #[arg(long, default_value_t = 20.0)]
        freq_hz: f64,
        /// Displacement amplitude X, mm.
        #[arg(long, default_value_t = 0.18)]
        amplitude_mm: f64,
        /// Mean torque T0, N·m (0 = motor open circuit; the paper's preload is 1).
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        mean_torque_nm: f64,
        /// Dynamic torque amplitude Ta, N·m.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        torque_amplitude_nm: f64,
        /// Torque phase φ relative to the displacement, degrees.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        torque_phase_deg: f64,
        /// Settling time before measuring, s.
        #[arg(long, default_value_t = 1.5)]
        settle_s: f64,
        /// Measuring time, s (whole periods).
        #[arg(long, default_value_t = 1.0)]
        measure_s: f64,
        /// Plant tick rate, Hz.
        #[arg(long, default_value_t = 10_000.0)]
        rate_hz: f64,
        /// Search the torque amplitude and phase that null the fundamental (the paper's
        /// procedure); --torque-amplitude-nm and --torque-phase-deg are then ignored.
        #[arg(long)]
        search: bool,
        /// A TOML parameter file.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write the figures as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write every tick's channels as CSV to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
}

/// Shared by the real-time processes.
#[derive(clap::Args)]
struct RunArgs {
    /// Namespace of the services (runs with different namespaces coexist).
    #[arg(long, env = bridge::service::NAMESPACE_ENV, default_value = bridge::service::DEFAULT_NAMESPACE)]
    namespace: String,
    /// Tick rate, Hz (1000 to 100000).
    #[arg(long, default_value_t = 10_000.0)]
    rate_hz: f64,
    /// Run time, s (0: until SIGINT or SIGTERM).
    #[arg(long, default_value_t = 0.0)]
    duration_s: f64,
    /// How to wait between ticks: spin (busy-poll), block (events and sleeps), hybrid (sleep, then spin).
    #[arg(long, default_value = "spin")]
    wait: WaitMode,
    /// hybrid: stop sleeping this long before the deadline, µs.
    #[arg(long, default_value_t = 20.0)]
    spin_margin_us: f64,
    /// Pin the process to this CPU.
    #[arg(long)]
    cpu: Option<usize>,
    /// Run under SCHED_FIFO at this priority (1-99), if permitted.
    #[arg(long)]
    rt_priority: Option<i32>,
    /// Lock the process's memory (mlockall), if permitted.
    #[arg(long)]
    mlock: bool,
    /// Excitation frequency, Hz (x = X·sin(2πft)).
    #[arg(long, default_value_t = 20.0)]
    freq_hz: f64,
    /// Excitation amplitude X, mm.
    #[arg(long, default_value_t = 0.18)]
    amplitude_mm: f64,
    /// Step the excitation frequency to this value (phase-continuous), Hz.
    #[arg(long, requires = "step_at_s")]
    step_to_hz: Option<f64>,
    /// When the frequency steps, s of simulated time.
    #[arg(long, requires = "step_to_hz")]
    step_at_s: Option<f64>,
    /// Wait for every command instead of keeping time: as fast as both processes go, and
    /// bit-identical to running plant and controller in one process.
    #[arg(long)]
    lockstep: bool,
    /// Lock-step: give up when one answer takes longer than this, s.
    #[arg(long, default_value_t = 2.0)]
    lockstep_timeout_s: f64,
    /// Torque held when the controller is absent or silent, N·m (default: the mean of the recent
    /// commands, i.e. zero dynamic torque with the preload kept).
    #[arg(long, allow_negative_numbers = true)]
    safe_torque_nm: Option<f64>,
    /// Misses in a row after which the safe torque is held.
    #[arg(long, default_value_t = 10)]
    safe_after_misses: u64,
    /// Commands beyond ±this are refused as out of range, N·m (the drive clips at its peak).
    #[arg(long, default_value_t = 18.0)]
    command_limit_nm: f64,
    /// Settling time before the transmitted force is measured, s.
    #[arg(long, default_value_t = 1.0)]
    settle_s: f64,
    /// Give up if no controller connects within this time, s (0: wait forever).
    #[arg(long, default_value_t = 0.0)]
    start_timeout_s: f64,
    /// A TOML parameter file.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Write the run summary as JSON to this file.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Also write ticks.u32 into --out: each tick's round trip, ns (u32 LE; 0 none due,
    /// 4294967295 a deadline miss). Needs --duration-s (its buffer is filled before the loop).
    #[arg(long)]
    tick_log: bool,
    /// Write the latency histograms (.hgrm) into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum Table {
    #[value(name = "1")]
    One,
    #[value(name = "3")]
    Three,
}

/// A failure and the exit status it gives: 2 for bad input (flags, parameter files), 1 otherwise.
struct Failure {
    status: u8,
    error: anyhow::Error,
}

fn bad_input(error: impl Into<anyhow::Error>) -> Failure {
    Failure { status: 2, error: error.into() }
}

impl From<anyhow::Error> for Failure {
    fn from(error: anyhow::Error) -> Self {
        Failure { status: 1, error }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("plant: error: {:#}", f.error);
            ExitCode::from(f.status)
        }
    }
}

fn load(config: Option<&Path>) -> Result<Params, Failure> {
    match config {
        Some(path) => Params::load(path).map_err(bad_input),
        None => Ok(Params::table3()),
    }
}

/// Creates the parent folder of an output file if it is missing.
fn ensure_parent(path: &Path) -> Result<()> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))
        }
        _ => Ok(()),
    }
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    ensure_parent(path)?;
    let text = serde_json::to_string_pretty(value)?;
    std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Run(args) => run_realtime(&args)?,
        Command::Params { print, config } => {
            let params = load(config.as_deref())?;
            if print {
                print!("{}", params.to_toml());
            } else {
                println!("parameters valid");
            }
        }
        Command::Linear { table, config, freq_hz, amplitude_mm, json } => {
            if !(freq_hz.is_finite() && freq_hz > 0.0 && amplitude_mm.is_finite() && amplitude_mm > 0.0) {
                return Err(bad_input(anyhow::anyhow!("--freq-hz and --amplitude-mm must be positive and finite")));
            }
            let lp = match (config, table) {
                (Some(path), _) => LinearParams::from_params(&load(Some(&path))?, &path.display().to_string()),
                (None, Table::One) => LinearParams::table1(),
                (None, Table::Three) => LinearParams::from_params(&Params::table3(), "Table 3"),
            };
            let r = lp.report(amplitude_mm * 1e-3, freq_hz);
            println!("linear analysis ({})", lp.name);
            println!("  gear ratio A/D (eq 1)                 {:10.1} rad/m", r.gear_ratio_rad_per_m);
            println!("  equivalent mass (eq 13)               {:10.1} kg", r.equivalent_mass_kg);
            println!("  natural frequency (eq 12)             {:10.2} Hz", r.natural_frequency_hz);
            println!("  damping ratio                         {:10.3}", r.damping_ratio);
            match r.resonant_frequency_hz {
                Some(f) => println!("  resonant frequency (eq 14)            {f:10.2} Hz"),
                None => println!("  resonant frequency (eq 14)                  none (2ζ² >= 1)"),
            }
            println!("  torsional stiffness k2 (eq 3)         {:10.2} N·m/rad", r.torsional_stiffness_nm_per_rad);
            println!(
                "  k2 at the output (A/D)²·k2            {:10.1} kN/mm",
                r.output_transmission_stiffness_kn_per_mm
            );
            println!("  rotor-on-fluid mode, piston held      {:10.1} Hz", r.locked_piston_mode_hz);
            println!("  least required torque (eq 6) at       {:10.2} Hz", r.minimum_torque_frequency_hz);
            println!("  least passive force (eq 7) at         {:10.2} Hz", r.minimum_passive_force_frequency_hz);
            println!(
                "  loss-free torque (D/A)·k·X            {:10.3} N·m  (at {} Hz, {} mm; eq 6 needs {:.3} N·m)",
                r.loss_free_torque.torque_nm, freq_hz, amplitude_mm, r.loss_free_torque.required_torque_eq6_nm
            );
            if let Some(path) = json {
                write_json(&path, &r)?;
            }
        }
        Command::Simulate {
            freq_hz,
            amplitude_mm,
            mean_torque_nm,
            torque_amplitude_nm,
            torque_phase_deg,
            settle_s,
            measure_s,
            rate_hz,
            search,
            config,
            json,
            csv,
        } => {
            let params = load(config.as_deref())?;
            let spec = SimSpec {
                freq_hz,
                amplitude_m: amplitude_mm * 1e-3,
                mean_torque_nm,
                torque_amplitude_nm,
                torque_phase_deg,
                settle_s,
                measure_s,
                rate_hz,
            };
            spec.validate().map_err(|e| bad_input(anyhow::anyhow!(e)))?;
            let spec = if search {
                let found = sim::search_cancelling_torque(&params, &spec, 1e-4);
                println!(
                    "search: Ta = {:.4} N·m, φ = {:.2}° after {} simulations",
                    found.torque_amplitude_nm, found.torque_phase_deg, found.evaluations
                );
                SimSpec {
                    torque_amplitude_nm: found.torque_amplitude_nm,
                    torque_phase_deg: found.torque_phase_deg,
                    ..spec
                }
            } else {
                spec
            };
            let report = match csv {
                Some(path) => simulate_to_csv(&params, &spec, &path)?,
                None => sim::simulate(&params, &spec, |_, _| {}),
            };
            print_report(&report);
            if let Some(path) = json {
                let mut value = serde_json::to_value(&report).map_err(anyhow::Error::from)?;
                if let Some(map) = value.as_object_mut() {
                    map.insert("torque_amplitude_nm".into(), spec.torque_amplitude_nm.into());
                    map.insert("torque_phase_deg".into(), spec.torque_phase_deg.into());
                    map.insert("mean_torque_nm".into(), spec.mean_torque_nm.into());
                }
                write_json(&path, &value)?;
            }
        }
    }
    Ok(())
}

fn simulate_to_csv(params: &Params, spec: &SimSpec, path: &Path) -> Result<sim::SimReport> {
    ensure_parent(path)?;
    let file = std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "time_s,torque_demand_nm,applied_torque_nm,{},flags", bridge::Channels::NAMES.join(","))?;
    let mut failed = None;
    let report = sim::simulate(params, spec, |demand, out| {
        if failed.is_some() {
            return;
        }
        let mut line = format!("{},{},{}", out.sim_time_s, demand, out.applied_torque_nm);
        for v in out.channels.as_array() {
            line.push(',');
            line.push_str(&v.to_string());
        }
        if let Err(e) = writeln!(w, "{line},{}", out.flags) {
            failed = Some(e);
        }
    });
    if let Some(e) = failed {
        return Err(e).with_context(|| format!("writing {}", path.display()));
    }
    w.flush().with_context(|| format!("writing {}", path.display()))?;
    Ok(report)
}

fn print_report(r: &sim::SimReport) {
    println!(
        "operating point: {} Hz, {} mm ({} ticks measured, substep {:.1} µs)",
        r.freq_hz,
        r.amplitude_mm,
        r.samples,
        r.substep_s * 1e6
    );
    println!(
        "  apparent stiffness, RMS          {:8.3} kN/mm   (spring alone {:.1})",
        r.apparent_stiffness_rms_kn_per_mm, r.spring_stiffness_kn_per_mm
    );
    println!(
        "  apparent stiffness, fundamental  {:8.3} kN/mm   phase {:.1}°",
        r.apparent_stiffness_fundamental_kn_per_mm, r.fundamental_phase_deg
    );
    println!(
        "  net force RMS                    {:8.1} N       reduction x{:.2} (RMS), x{:.1} (fundamental)",
        r.net_force_rms_n, r.rms_reduction, r.fundamental_reduction
    );
    println!(
        "  P1 {:.1}..{:.1} bar, P2 {:.1}..{:.1} bar, torque peak {:.3} N·m{}",
        r.p1_bar_min,
        r.p1_bar_max,
        r.p2_bar_min,
        r.p2_bar_max,
        r.torque_peak_nm,
        if r.saturated { ", SATURATED" } else { "" }
    );
}

fn run_realtime(a: &RunArgs) -> Result<(), Failure> {
    let params = load(a.config.as_deref())?;
    let namespace = bridge::Namespace::new(&a.namespace).map_err(bad_input)?;
    let bad = |m: String| bad_input(anyhow::anyhow!(m));
    if !(a.rate_hz.is_finite() && (1_000.0..=100_000.0).contains(&a.rate_hz)) {
        return Err(bad(format!("--rate-hz must be within 1000..=100000, got {}", a.rate_hz)));
    }
    for (name, v) in [
        ("duration-s", a.duration_s),
        ("settle-s", a.settle_s),
        ("start-timeout-s", a.start_timeout_s),
        ("spin-margin-us", a.spin_margin_us),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(format!("--{name} must be zero or positive and finite, got {v}")));
        }
    }
    if !(a.command_limit_nm.is_finite() && a.command_limit_nm > 0.0) {
        return Err(bad(format!("--command-limit-nm must be positive, got {}", a.command_limit_nm)));
    }
    let safe_torque = match a.safe_torque_nm {
        Some(t) if !(t.is_finite() && t.abs() <= a.command_limit_nm) => {
            return Err(bad(format!("--safe-torque-nm must be finite and within --command-limit-nm, got {t}")));
        }
        Some(t) => plant::run::SafeTorque::Fixed(t),
        None => plant::run::SafeTorque::HoldMean,
    };
    let amplitude_m = a.amplitude_mm * 1e-3;
    let excitation = match (a.step_to_hz, a.step_at_s) {
        (Some(then_hz), Some(at_s)) => plant::Excitation::SineStep { amplitude_m, freq_hz: a.freq_hz, then_hz, at_s },
        _ => plant::Excitation::Sine { amplitude_m, freq_hz: a.freq_hz },
    };
    excitation.validate().map_err(bad_input)?;
    if excitation.max_frequency_hz() * 2.0 >= a.rate_hz {
        return Err(bad(format!("the excitation frequency must be below half of --rate-hz {}", a.rate_hz)));
    }
    if a.tick_log && (a.out.is_none() || a.duration_s <= 0.0) {
        return Err(bad("--tick-log needs --out (its folder) and --duration-s (its length)".to_string()));
    }
    for path in [&a.summary].into_iter().flatten() {
        ensure_parent(path)?;
    }
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let cfg = RunConfig {
        namespace,
        rate_hz: a.rate_hz,
        ticks: (a.duration_s > 0.0).then(|| (a.duration_s * a.rate_hz).round() as u64),
        lockstep: a.lockstep,
        wait: a.wait,
        spin_margin_ns: (a.spin_margin_us * 1e3) as u64,
        safe_torque,
        safe_after_misses: a.safe_after_misses.max(1),
        command_limit_nm: a.command_limit_nm,
        settle_s: a.settle_s,
        start_timeout_s: (a.start_timeout_s > 0.0).then_some(a.start_timeout_s),
        drain_ns: 1_000_000_000,
        lockstep_timeout_ns: (a.lockstep_timeout_s * 1e9) as u64,
        out_dir: a.out.clone(),
        tick_log: a.tick_log,
    };
    bridge::service::init_logging();
    bridge::signal::install_termination_handler();
    let notes =
        bridge::rt::apply(&bridge::rt::RtOptions { cpu: a.cpu, rt_priority: a.rt_priority, lock_memory: a.mlock });
    for n in &notes {
        println!("plant: {n}");
    }
    let summary = plant::run::run(&params, excitation, &cfg, notes).map_err(anyhow::Error::from)?;
    print_run_summary(&summary);
    if let Some(path) = &a.summary {
        write_json(path, &summary)?;
    }
    Ok(())
}

fn print_run_summary(s: &bridge::summary::PlantSummary) {
    let rt = &s.latency_ns.round_trip;
    println!(
        "plant: {} ticks at {} Hz ({}) in {:.2} s: {} on time, {} missed, {} late, {} rejected, {} lost, {} in safe state",
        s.cycles,
        s.rate_hz,
        s.wait,
        s.duration_s,
        s.on_time_commands,
        s.deadline_misses,
        s.late_commands,
        s.rejected_commands,
        s.lost_commands,
        s.safe_state_ticks
    );
    println!(
        "plant: round trip p50 {:.2} µs, p99 {:.2} µs, p99.9 {:.2} µs, p99.99 {:.2} µs, max {:.2} µs ({} answers)",
        rt.p50 as f64 * 1e-3,
        rt.p99 as f64 * 1e-3,
        rt.p999 as f64 * 1e-3,
        rt.p9999 as f64 * 1e-3,
        rt.max as f64 * 1e-3,
        rt.count
    );
    if s.outages > 0 {
        println!(
            "plant: loop broken {} times for {:.3} s in all (longest {:.3} s); {} dead controller(s) found",
            s.outages, s.broken_s, s.longest_outage_s, s.controller_deaths
        );
    }
    if let Some(r) = s.lockstep_steps_per_s {
        println!("plant: lock-step {:.0} steps/s; channels digest {}", r, s.channels_digest);
    }
    if let Some(f) = &s.force {
        println!(
            "plant: net force over {:.1} s: {:.2} kN/mm RMS, {:.3} kN/mm fundamental (spring alone {:.1}): reduction x{:.2} RMS, x{:.1} fundamental",
            f.measured_s,
            f.apparent_stiffness_rms_kn_per_mm,
            f.apparent_stiffness_fundamental_kn_per_mm,
            f.spring_stiffness_kn_per_mm,
            f.rms_reduction,
            f.fundamental_reduction
        );
    }
}
