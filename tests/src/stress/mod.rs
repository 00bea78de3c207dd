//! `hil stress`: the closed loop at several rates, with same-run baselines (bare iceoryx2 and
//! raw shared-memory ping-pongs of the same payloads on the same schedule) and an optional
//! competing CPU load.
//!
//! - [`trials`]: one trial of each loop (the bridge, the baselines), the load, their medians.
//! - [`statistics`]: quantiles, ratios and bootstrap intervals over tick-log windows.
//! - [`viz_windows`]: what viz costs the loop, in one run with viz attached and detached.
//! - [`record_windows`]: what recording costs it, in one run recorded in every other window.
//! - [`limit`]: lock-step's limit, from the plant's and the law's steps measured in process.
//! - [`report`]: the table it prints.

pub mod baseline;
mod limit;
mod record_windows;
mod report;
mod statistics;
mod trials;
mod viz_windows;

use std::path::PathBuf;

use anyhow::{Context, Result};
use bridge::pacing::WaitMode;
use bridge::summary::Percentiles;
use bridge_runtime::rt::ObserverPriority;
use serde::Serialize;

use trials::{Load, back_to_back, baseline, bridge_run, machine, median, native_run};

use baseline::Transport;

pub use record_windows::{RecordEffect, measure_record_effect};
pub use report::print;
pub use statistics::WindowedEffect;
pub use viz_windows::{VIZ_SETTLE_S, VizEffect, measure_viz_effect};

/// What `hil stress` runs.
#[derive(Debug, Clone)]
pub struct StressSpec {
    /// Tick rates, Hz.
    pub rates: Vec<f64>,
    /// Measure the local loop (one domain): the `bridge` rows.
    pub local: bool,
    /// Measure the relayed loop (two domains, two relays over Zenoh): the `zenoh` rows.
    pub zenoh: bool,
    /// Time per measurement, s.
    pub duration_s: f64,
    /// Wait mode of the bridge's processes (the baselines spin).
    pub wait: WaitMode,
    /// Measure the baselines too.
    pub baseline: bool,
    /// Add a competing CPU load (one busy process per CPU).
    pub load_cpu: bool,
    /// Also measure what viz costs the loop: one long run per rate with viz attached and
    /// detached in alternating windows ([`measure_viz_effect`]).
    pub with_viz: bool,
    /// Also measure what recording (`--record`) costs the loop: one long run per rate recorded
    /// in every other window ([`measure_record_effect`]).
    pub with_record: bool,
    /// Windows of those runs (half with viz attached, or recorded).
    pub viz_windows: usize,
    /// Length of a window, s.
    pub viz_window_s: f64,
    /// viz's `--priority`.
    pub viz_priority: ObserverPriority,
    /// Pin the bridge's plant to this CPU.
    pub plant_cpu: Option<usize>,
    /// Pin the bridge's controller to this CPU.
    pub controller_cpu: Option<usize>,
    /// Pin viz to this CPU.
    pub viz_cpu: Option<usize>,
    /// Lock-step unpinned (`--no-pin`).
    pub no_pin: bool,
    /// Trials per measurement, interleaved (bridge, iceoryx2, raw, bridge, ...); each row is
    /// the element-wise median of its trials, so one host stall does not decide a ratio.
    pub repeat: usize,
    /// Folder for the runs' files.
    pub dir: PathBuf,
    /// The controller under test (default: ours, passive).
    pub under_test: crate::spec::UnderTest,
}

/// One measurement.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct StressRow {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// `bridge`, `zenoh` (the bridge relayed between two domains), `iceoryx2`, `raw`, or, beside
    /// an FMU under test (`--controller-fmu`), `native`: our adaptive law in the same runner.
    pub transport: String,
    /// Trials this row is the median of.
    pub trials: usize,
    /// Ticks per trial.
    pub cycles: u64,
    /// Deadlines missed: ticks whose answer was not there in time and, for the bridge, the tick
    /// slots a stall of the plant skipped (the baselines replay those and miss them).
    pub misses: u64,
    /// The bridge's skipped slots among `misses` (0 for the baselines).
    pub stalled_ticks: u64,
    /// misses / (cycles + stalled_ticks).
    pub miss_rate: f64,
    /// Answers after their deadline.
    pub late: u64,
    /// The controller's compute time per answer, p50, ns, as it measured it (none: the
    /// baselines, or a controller that wrote no summary).
    pub controller_compute_p50_ns: Option<u64>,
    /// Round trip from the scheduled tick time, ns.
    pub round_trip: Percentiles,
}

/// The bridge against the baselines at one rate.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct Ratios {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Bridge round-trip p50 / bare iceoryx2 p50.
    pub p50_bridge_over_iceoryx2: f64,
    /// Bridge round-trip p50 / raw shared memory p50.
    pub p50_bridge_over_raw: f64,
    /// Bridge round-trip p99 / bare iceoryx2 p99.
    pub p99_bridge_over_iceoryx2: f64,
    /// Bridge miss rate minus the raw loop's.
    pub miss_rate_bridge_minus_raw: f64,
}

/// The machine the figures were measured on.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct Machine {
    /// CPUs available.
    pub cpus: usize,
    /// CPU model.
    pub cpu_model: String,
    /// Kernel release.
    pub kernel: String,
}

/// What `hil stress` reports.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct StressReport {
    /// The machine.
    pub machine: Machine,
    /// Wait mode of the bridge.
    pub wait: String,
    /// `cpu` or `none`.
    pub load: String,
    /// Time per measurement, s.
    pub duration_s: f64,
    /// The measurements.
    pub rows: Vec<StressRow>,
    /// The ratios, where baselines were measured.
    pub ratios: Vec<Ratios>,
    /// viz attached against detached, where measured.
    pub viz_effect: Vec<VizEffect>,
    /// Recording against not, where measured.
    pub record_effect: Vec<RecordEffect>,
    /// Lock-step across the processes (10 kHz model step, 35 times `--duration-s` of it),
    /// steps/s (median of the trials).
    pub lockstep_steps_per_s: Option<f64>,
    /// With `--baseline`: the lock-step ceiling, a bare iceoryx2 back-to-back ping-pong of the
    /// same payloads and as many round trips, in the same run, round trips/s (median).
    #[serde(default)]
    pub lockstep_ceiling_per_s: Option<f64>,
    /// `lockstep_steps_per_s / lockstep_ceiling_per_s`.
    #[serde(default)]
    pub lockstep_over_ceiling: Option<f64>,
    /// With `--baseline`: the plant's step at 10 kHz, measured in this process, ns (median).
    #[serde(default)]
    pub lockstep_plant_step_ns: Option<f64>,
    /// With `--baseline`: the law's step, measured in this process, ns (median).
    #[serde(default)]
    pub lockstep_law_step_ns: Option<f64>,
    /// With `--baseline`: the back-to-back round trip, ns (1e9 / `lockstep_ceiling_per_s`).
    #[serde(default)]
    pub lockstep_round_trip_ns: Option<f64>,
    /// With `--baseline`: lock-step's limit, 1 / (round trip + plant step + law step), steps/s.
    #[serde(default)]
    pub lockstep_limit_per_s: Option<f64>,
    /// `lockstep_steps_per_s / lockstep_limit_per_s`: 1 less the share of a step that is the
    /// loops' bookkeeping.
    #[serde(default)]
    pub lockstep_over_limit: Option<f64>,
    /// The CPU lock-step's plant (and the ceiling's pinger) ran on, if pinned.
    #[serde(default)]
    pub lockstep_plant_cpu: Option<usize>,
    /// The CPU lock-step's controller (and the ceiling's ponger) ran on, if pinned.
    #[serde(default)]
    pub lockstep_controller_cpu: Option<usize>,
    /// The controller the bridge's rows drove: a user's command line, or none for ours (passive)
    /// or `controller_fmu`.
    pub controller_cmd: Option<String>,
    /// The FMU the bridge's rows drove in our runner, or none.
    #[serde(default)]
    pub controller_fmu: Option<PathBuf>,
}

/// Lock-step's figures: its speed and, with the baselines, its ceiling and its limit (medians
/// of interleaved trials), and where it ran.
#[derive(Debug, Default)]
struct Lockstep {
    steps_per_s: Option<f64>,
    ceiling_per_s: Option<f64>,
    costs: Option<limit::StepCosts>,
    cpus: (Option<usize>, Option<usize>),
}

/// A lock-step trial's simulated time, in `--duration-s`: lock-step runs near a hundred times
/// faster than real time, so its trial takes about as long as a real-time one (the default 3 s:
/// 105 s, a million steps at 10 kHz), and a stall of the host is not most of it.
const LOCKSTEP_DURATIONS: f64 = 35.0;

/// Lock-step's trials: each a run, and with the baselines the back-to-back ping-pong on the same
/// CPUs and the plant's and the law's steps in process.
fn lockstep(spec: &StressSpec) -> Result<Lockstep> {
    let (mut steps, mut ceilings, mut plants, mut laws) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut cpus = (None, None);
    for trial in 0..spec.repeat.max(1) {
        let mut run = trials::bridge_spec(10_000.0, spec, true, false, &format!("lockstep-{trial}"))?;
        run.duration_s = (run.duration_s * LOCKSTEP_DURATIONS).min(bridge_runtime::cli::MAX_RUN_S);
        let prepared = run.prepare()?;
        let s = crate::session::run(&prepared.launch)?;
        cpus = (s.plant_cpu, s.controller_cpu);
        steps.extend(s.plant.lockstep_steps_per_s);
        if spec.baseline {
            ceilings.push(back_to_back(s.plant.cycles, spec, cpus)?);
            let c = limit::step_costs(&prepared)?;
            plants.push(c.plant_step_ns);
            laws.push(c.law_step_ns);
        }
    }
    let mid = |mut v: Vec<f64>| (!v.is_empty()).then(|| limit::median(&mut v));
    let costs =
        mid(plants).zip(mid(laws)).map(|(plant_step_ns, law_step_ns)| limit::StepCosts { plant_step_ns, law_step_ns });
    Ok(Lockstep { steps_per_s: mid(steps), ceiling_per_s: mid(ceilings), costs, cpus })
}

/// One trial of a bridge loop as a row.
fn row(rate_hz: f64, b: &crate::session::RunSummary, transport: &str) -> StressRow {
    StressRow {
        rate_hz,
        transport: transport.into(),
        trials: 1,
        cycles: b.plant.cycles,
        misses: b.plant.deadline_misses + b.plant.stalled_ticks,
        stalled_ticks: b.plant.stalled_ticks,
        miss_rate: (b.plant.deadline_misses + b.plant.stalled_ticks) as f64
            / (b.plant.cycles + b.plant.stalled_ticks).max(1) as f64,
        late: b.plant.late_commands,
        controller_compute_p50_ns: b.controller.as_ref().map(|c| c.latency_ns.compute.p50),
        round_trip: b.plant.latency_ns.round_trip,
    }
}

/// The trials of one rate, interleaved, each kind's rows.
#[derive(Default)]
struct Trials {
    bridges: Vec<StressRow>,
    relayed: Vec<StressRow>,
    natives: Vec<StressRow>,
    ioxs: Vec<StressRow>,
    raws: Vec<StressRow>,
}

/// Runs the trials of `rate`: the bridge (local, relayed), our native law beside an FMU under
/// test, the baselines.
fn trials(rate: f64, spec: &StressSpec) -> Result<Trials> {
    let tag = format!("{rate}").replace('.', "_");
    let mut t = Trials::default();
    for trial in 0..spec.repeat.max(1) {
        for (relay, rows, name) in [(false, &mut t.bridges, "bridge"), (true, &mut t.relayed, "zenoh")] {
            if (relay && !spec.zenoh) || (!relay && !spec.local) {
                continue;
            }
            let b = bridge_run(rate, spec, false, relay, trial)?;
            if !b.accounting.accounted {
                anyhow::bail!("the {name} run at {rate} Hz does not account for every sample; see {}", b.dir);
            }
            rows.push(row(rate, &b, name));
        }
        if spec.local && spec.under_test.controller_fmu.is_some() {
            let n = native_run(rate, spec, trial)?;
            if !n.accounting.accounted {
                anyhow::bail!("the native run at {rate} Hz does not account for every sample; see {}", n.dir);
            }
            t.natives.push(row(rate, &n, "native"));
        }
        if spec.baseline {
            t.ioxs.push(baseline(Transport::Iceoryx2, rate, spec, &format!("{tag}-{trial}"))?);
            t.raws.push(baseline(Transport::Raw, rate, spec, &format!("{tag}-{trial}"))?);
        }
    }
    Ok(t)
}

/// Runs every measurement.
pub fn stress(spec: &StressSpec) -> Result<StressReport> {
    std::fs::create_dir_all(&spec.dir).with_context(|| format!("creating {}", spec.dir.display()))?;
    let mut rows = Vec::new();
    let mut ratios = Vec::new();
    let (mut viz_effect, mut record_effect) = (Vec::new(), Vec::new());
    for &rate in &spec.rates {
        let _load = if spec.load_cpu {
            Some(Load::start((spec.duration_s * 3.0 + 10.0) * spec.repeat as f64, &spec.dir)?)
        } else {
            None
        };
        let Trials { bridges, relayed, natives, ioxs, raws } = trials(rate, spec)?;
        // The rows beside the bridge's: relayed, and our law native beside an FMU.
        let relayed: Vec<StressRow> = [relayed, natives].iter().filter(|t| !t.is_empty()).map(|t| median(t)).collect();
        if bridges.is_empty() {
            rows.extend(relayed);
            continue;
        }
        let bridge = median(&bridges);
        if spec.with_viz {
            viz_effect.push(measure_viz_effect(rate, spec)?);
        }
        if spec.with_record {
            record_effect.push(measure_record_effect(rate, spec)?);
        }
        if spec.baseline {
            let (iox, raw) = (median(&ioxs), median(&raws));
            let r = |a: u64, b: u64| if b > 0 { a as f64 / b as f64 } else { f64::NAN };
            ratios.push(Ratios {
                rate_hz: rate,
                p50_bridge_over_iceoryx2: r(bridge.round_trip.p50, iox.round_trip.p50),
                p50_bridge_over_raw: r(bridge.round_trip.p50, raw.round_trip.p50),
                p99_bridge_over_iceoryx2: r(bridge.round_trip.p99, iox.round_trip.p99),
                miss_rate_bridge_minus_raw: bridge.miss_rate - raw.miss_rate,
            });
            rows.extend([bridge].into_iter().chain(relayed).chain([iox, raw]));
        } else {
            rows.extend([bridge].into_iter().chain(relayed));
        }
    }
    let ls = if !spec.local {
        Lockstep::default()
    } else {
        let _load = if spec.load_cpu { Some(Load::start(spec.duration_s + 10.0, &spec.dir)?) } else { None };
        lockstep(spec)?
    };
    let round_trip_ns = ls.ceiling_per_s.map(|c| 1e9 / c);
    let limit = round_trip_ns.zip(ls.costs).map(|(r, c)| limit::limit_per_s(r, c));
    Ok(StressReport {
        machine: machine(),
        wait: spec.wait.to_string(),
        load: if spec.load_cpu { "cpu".into() } else { "none".into() },
        duration_s: spec.duration_s,
        rows,
        ratios,
        viz_effect,
        record_effect,
        lockstep_steps_per_s: ls.steps_per_s,
        lockstep_ceiling_per_s: ls.ceiling_per_s,
        lockstep_over_ceiling: ls.steps_per_s.zip(ls.ceiling_per_s).map(|(l, c)| l / c),
        lockstep_plant_step_ns: ls.costs.map(|c| c.plant_step_ns),
        lockstep_law_step_ns: ls.costs.map(|c| c.law_step_ns),
        lockstep_round_trip_ns: round_trip_ns,
        lockstep_limit_per_s: limit,
        lockstep_over_limit: ls.steps_per_s.zip(limit).map(|(l, m)| l / m),
        lockstep_plant_cpu: ls.cpus.0,
        lockstep_controller_cpu: ls.cpus.1,
        controller_cmd: spec.under_test.controller_cmd.clone(),
        controller_fmu: spec.under_test.controller_fmu.clone(),
    })
}
