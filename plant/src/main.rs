//! `plant`: the Resonant EHA rig. `params`, `linear` and `simulate` work in process; `run` is the
//! real-time process behind the bridge.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use bridge_runtime::cli::{bad_input, duration_s, excitation_hz, finite, positive, tick_rate_hz, time_s};
use clap::{Parser, Subcommand, ValueEnum};

use plant::Params;
use plant::cli::RunArgs;
use plant::linear::LinearParams;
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
    #[command(name = plant::cli::RUN)]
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
    Linear(LinearArgs),
    /// Simulate one operating point in process: x = X·sin(2πft), T = T0 + Ta·sin(2πft + φ).
    Simulate(Box<SimulateArgs>),
    /// Write the rig as an FMI 3.0 co-simulation FMU, for Simulink, Modelica tools and FMPy.
    #[command(name = "export-fmu")]
    ExportFmu {
        /// Where the FMU goes.
        #[arg(value_name = "OUT.fmu")]
        out: PathBuf,
        /// A TOML parameter file, baked in as the FMU's parameters' start values.
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

#[derive(clap::Args)]
struct LinearArgs {
    /// Which parameter table: 1 (the example of Section 2.3) or 3 (the prototype).
    #[arg(long, default_value = "3")]
    table: Table,
    /// A TOML parameter file (its linear part is analysed; overrides --table).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Frequency of the loss-free torque figure, Hz.
    #[arg(long, default_value_t = 20.0, value_parser = excitation_hz)]
    freq_hz: f64,
    /// Displacement amplitude of the loss-free torque figure, mm.
    #[arg(long, default_value_t = 0.18, value_parser = positive)]
    amplitude_mm: f64,
    /// Write the whole report (with Bode data) as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(clap::Args)]
struct SimulateArgs {
    /// Excitation frequency f, Hz.
    #[arg(long, default_value_t = 20.0, value_parser = excitation_hz)]
    freq_hz: f64,
    /// Displacement amplitude X, mm.
    #[arg(long, default_value_t = 0.18, value_parser = positive)]
    amplitude_mm: f64,
    /// Mean torque T0, N·m (0 = motor open circuit; the paper's preload is 1).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = finite)]
    mean_torque_nm: f64,
    /// Dynamic torque amplitude Ta, N·m.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = finite)]
    torque_amplitude_nm: f64,
    /// Torque phase φ relative to the displacement, degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = finite)]
    torque_phase_deg: f64,
    /// Settling time before measuring, s.
    #[arg(long, default_value_t = 1.5, value_parser = time_s)]
    settle_s: f64,
    /// Measuring time, s (whole periods).
    #[arg(long, default_value_t = 1.0, value_parser = duration_s)]
    measure_s: f64,
    /// Plant tick rate, Hz.
    #[arg(long, default_value_t = 10_000.0, value_parser = tick_rate_hz)]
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
}

#[derive(Clone, Copy, ValueEnum)]
enum Table {
    #[value(name = "1")]
    One,
    #[value(name = "3")]
    Three,
}

fn main() -> ExitCode {
    let cli: Cli = bridge_runtime::cli::parse("plant");
    let result = match cli.command {
        Command::Run(args) => run_realtime(&args),
        Command::Params { print, config } => params(print, config.as_deref()),
        Command::Linear(args) => linear(&args),
        Command::Simulate(args) => simulate(&args),
        Command::ExportFmu { out, config } => export_fmu(&out, config.as_deref()),
    };
    bridge_runtime::cli::exit("plant", result)
}

/// The FMU of the rig, from the library beside this binary, `config` baked in.
fn export_fmu(out: &Path, config: Option<&Path>) -> Result<()> {
    let params = load(config)?;
    if u32::try_from(params.sensors.seed).is_err() {
        return Err(bad_input(anyhow::anyhow!(
            "sensors.seed = {}: an FMU's seed is a UInt32, at most {}",
            params.sensors.seed,
            u32::MAX
        )));
    }
    let library = plant::fmu::LIBRARY.beside(&std::env::current_exe()?).map_err(bad_input)?;
    plant::fmu::export(&library, &params, out)?;
    println!(
        "wrote {} (FMI 3.0 co-simulation, model identifier {})",
        out.display(),
        plant::fmu::LIBRARY.model_identifier
    );
    Ok(())
}

/// A parameter file, or Table 3; a bad file is bad input.
fn load(config: Option<&Path>) -> Result<Params> {
    match config {
        Some(path) => Params::load(path).map_err(bad_input),
        None => Ok(Params::table3()),
    }
}

fn params(print: bool, config: Option<&Path>) -> Result<()> {
    let params = load(config)?;
    if print {
        print!("{}", params.to_toml());
    } else {
        println!("parameters valid");
    }
    Ok(())
}

fn linear(a: &LinearArgs) -> Result<()> {
    let lp = match (&a.config, a.table) {
        (Some(path), _) => LinearParams::from_params(&load(Some(path))?, &path.display().to_string()),
        (None, Table::One) => LinearParams::table1(),
        (None, Table::Three) => LinearParams::from_params(&Params::table3(), "Table 3"),
    };
    let (freq_hz, amplitude_mm) = (a.freq_hz, a.amplitude_mm);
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
    println!("  k2 at the output (A/D)²·k2            {:10.1} kN/mm", r.output_transmission_stiffness_kn_per_mm);
    println!("  rotor-on-fluid mode, piston held      {:10.1} Hz", r.locked_piston_mode_hz);
    println!("  least required torque (eq 6) at       {:10.2} Hz", r.minimum_torque_frequency_hz);
    println!("  least passive force (eq 7) at         {:10.2} Hz", r.minimum_passive_force_frequency_hz);
    println!(
        "  loss-free torque (D/A)·k·X            {:10.3} N·m  (at {} Hz, {} mm; eq 6 needs {:.3} N·m)",
        r.loss_free_torque.torque_nm, freq_hz, amplitude_mm, r.loss_free_torque.required_torque_eq6_nm
    );
    if let Some(path) = &a.json {
        bridge_runtime::files::write_json(path, &r)?;
    }
    Ok(())
}

fn simulate(a: &SimulateArgs) -> Result<()> {
    let params = load(a.config.as_deref())?;
    plant::cli::within_stroke(a.amplitude_mm, &params)?;
    let spec = SimSpec {
        freq_hz: a.freq_hz,
        amplitude_m: a.amplitude_mm * 1e-3,
        mean_torque_nm: a.mean_torque_nm,
        torque_amplitude_nm: a.torque_amplitude_nm,
        torque_phase_deg: a.torque_phase_deg,
        settle_s: a.settle_s,
        measure_s: a.measure_s,
        rate_hz: a.rate_hz,
    };
    plant::cli::below_nyquist(a.freq_hz, a.rate_hz)?;
    let spec = if a.search {
        let found = sim::search_cancelling_torque(&params, &spec, 1e-4);
        println!(
            "search: Ta = {:.4} N·m, φ = {:.2}° after {} simulations",
            found.torque_amplitude_nm, found.torque_phase_deg, found.evaluations
        );
        SimSpec { torque_amplitude_nm: found.torque_amplitude_nm, torque_phase_deg: found.torque_phase_deg, ..spec }
    } else {
        spec
    };
    let report = match &a.csv {
        Some(path) => simulate_to_csv(&params, &spec, path)?,
        None => sim::simulate(&params, &spec, |_, _| {}),
    };
    print_report(&report);
    if let Some(path) = &a.json {
        let mut value = serde_json::to_value(&report)?;
        if let Some(map) = value.as_object_mut() {
            map.insert("torque_amplitude_nm".into(), spec.torque_amplitude_nm.into());
            map.insert("torque_phase_deg".into(), spec.torque_phase_deg.into());
            map.insert("mean_torque_nm".into(), spec.mean_torque_nm.into());
        }
        bridge_runtime::files::write_json(path, &value)?;
    }
    Ok(())
}

fn simulate_to_csv(params: &Params, spec: &SimSpec, path: &Path) -> Result<sim::SimReport> {
    bridge_runtime::files::ensure_parent(path)?;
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
        r.net.apparent_stiffness_rms_kn_per_mm, r.net.spring_stiffness_kn_per_mm
    );
    println!(
        "  apparent stiffness, fundamental  {:8.3} kN/mm   phase {:.1}°",
        r.net.apparent_stiffness_fundamental_kn_per_mm, r.net.fundamental_phase_deg
    );
    println!(
        "  net force RMS                    {:8.1} N       reduction x{:.2} (RMS), x{:.1} (fundamental)",
        r.net.net_force_rms_n, r.net.rms_reduction, r.net.fundamental_reduction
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
    if r.envelope_ticks > 0 {
        println!(
            "  OUTSIDE THE MODEL'S ENVELOPE in {} measured ticks (a line pressure beyond the sensors' range, a force beyond the load cell's, or a non-finite state): these figures are not the rig's",
            r.envelope_ticks
        );
    } else if r.envelope_ticks_settling > 0 {
        println!(
            "  outside the model's envelope in {} ticks while settling (the start's transient), none measured",
            r.envelope_ticks_settling
        );
    }
}

fn run_realtime(a: &RunArgs) -> Result<()> {
    let params = load(a.config.as_deref())?;
    let (cfg, excitation) = a.config(&params)?;
    // An unwritable --out or --summary is found now, not after the run.
    let files: Vec<&std::path::Path> = a.summary.iter().chain(&a.record).map(PathBuf::as_path).collect();
    bridge_runtime::files::check_writable(a.out.as_deref(), &files).map_err(bad_input)?;
    a.loop_args.domain.select()?;
    bridge::service::init_logging();
    bridge::signal::install_termination_handler();
    let notes = bridge_runtime::rt::apply(&a.loop_args.rt_options());
    for n in &notes {
        println!("plant: {n}");
    }
    // A failed run's summary is written too (with its `error`): what it counted is kept.
    let (summary, failure) = match plant::realtime::run(&params, excitation, &cfg, notes) {
        Ok(s) => (s, None),
        Err(f) => (f.summary, Some(f.error)),
    };
    print_run_summary(&summary);
    if let Some(path) = &a.summary {
        bridge_runtime::files::write_summary(path, &summary)?;
    }
    match failure {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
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
    if let Some(f) = &s.faults {
        for line in f.lines(&s.latency_ns.injected_delay) {
            println!("plant: {line}");
        }
    }
    if let Some(r) = s.lockstep_steps_per_s {
        println!("plant: lock-step {:.0} steps/s; channels digest {}", r, s.channels_digest);
    }
    if let Some(f) = &s.force {
        println!("plant: {}", f.line());
    }
}
