//! `hil stress`: the closed loop at several rates, with same-run baselines (bare iceoryx2 and
//! raw shared-memory ping-pongs of the same payloads on the same schedule) and an optional
//! competing CPU load.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result};
use bridge::latency::Percentiles;
use bridge::stress::{self, Iceoryx2Side, RawSide};
use bridge::{Command, Namespace, SensorSample};
use serde::Serialize;

use crate::launch::{self, Proc};
use crate::run::{self, RunSpec};

/// What `hil stress` runs.
#[derive(Debug, Clone)]
pub struct StressSpec {
    /// Tick rates, Hz.
    pub rates: Vec<f64>,
    /// Time per measurement, s.
    pub duration_s: f64,
    /// Wait mode of the bridge's processes (the baselines spin).
    pub wait: String,
    /// Measure the baselines too.
    pub baseline: bool,
    /// Add a competing CPU load (one busy process per CPU).
    pub load_cpu: bool,
    /// Also run the bridge with viz attached (recording to a file) in every trial.
    pub with_viz: bool,
    /// Trials per measurement, interleaved (bridge, iceoryx2, raw, bridge, ...); each row is
    /// the element-wise median of its trials, so one host stall does not decide a ratio.
    pub repeat: usize,
    /// Folder for the runs' files.
    pub dir: PathBuf,
}

/// One measurement.
#[derive(Debug, Clone, Serialize)]
pub struct StressRow {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// `bridge`, `iceoryx2` or `raw`.
    pub transport: String,
    /// Trials this row is the median of.
    pub trials: usize,
    /// Ticks per trial.
    pub cycles: u64,
    /// Deadline misses.
    pub misses: u64,
    /// misses / cycles.
    pub miss_rate: f64,
    /// Answers after their deadline.
    pub late: u64,
    /// Round trip from the scheduled tick time, ns.
    pub round_trip: Percentiles,
}

/// The bridge against the baselines at one rate.
#[derive(Debug, Clone, Serialize)]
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

/// The bridge with viz attached against without, at one rate.
#[derive(Debug, Clone, Serialize)]
pub struct VizEffect {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Miss rate with viz / without.
    pub miss_rate_ratio: f64,
    /// Round-trip p99 with viz / without.
    pub p99_ratio: f64,
}

/// The machine the figures were measured on.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// CPUs available.
    pub cpus: usize,
    /// CPU model.
    pub cpu_model: String,
    /// Kernel release.
    pub kernel: String,
}

/// What `hil stress` reports.
#[derive(Debug, Clone, Serialize)]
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
    /// Lock-step across the processes (10 kHz model step), steps/s.
    pub lockstep_steps_per_s: Option<f64>,
}

fn machine() -> Machine {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu_model = cpuinfo
        .lines()
        .find_map(|l| l.strip_prefix("model name").and_then(|r| r.split(':').nth(1)))
        .unwrap_or("unknown")
        .trim()
        .to_string();
    Machine {
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        cpu_model,
        kernel: std::fs::read_to_string("/proc/sys/kernel/osrelease").unwrap_or_default().trim().to_string(),
    }
}

/// One busy process per CPU while it lives.
struct Load(Vec<Proc>);

impl Load {
    fn start(seconds: f64, dir: &std::path::Path) -> Result<Self> {
        let hil = std::env::current_exe().context("locating hil")?;
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let procs = (0..cpus)
            .map(|i| {
                Proc::spawn(
                    "load",
                    &hil,
                    &["burn".into(), "--seconds".into(), seconds.to_string()],
                    &dir.join(format!("load{i}.log")),
                )
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self(procs))
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        for p in &mut self.0 {
            p.stop(Duration::from_millis(200)).ok();
        }
    }
}

fn baseline(transport: &str, rate_hz: f64, spec: &StressSpec, tag: &str) -> Result<StressRow> {
    let ns_name = format!("stress-{}-{tag}-{transport}", std::process::id());
    let ns = Namespace::new(&ns_name)?;
    let hil = std::env::current_exe().context("locating hil")?;
    let args = ["pong".to_string(), "--transport".into(), transport.into(), "--namespace".into(), ns_name.clone()];
    let mut ponger = Proc::spawn("ponger", &hil, &args, &spec.dir.join(format!("pong-{tag}-{transport}.log")))?;
    let ticks = (spec.duration_s * rate_hz).round() as u64;
    let timeout = 20_000_000_000;
    let report = match transport {
        "raw" => stress::ping(&mut RawSide::open(&ns, true, timeout)?, rate_hz, ticks, timeout)?,
        _ => stress::ping(
            &mut Iceoryx2Side::<SensorSample, Command>::open(&ns, "ping", "ping", "pong")?,
            rate_hz,
            ticks,
            timeout,
        )?,
    };
    if ponger.wait_timeout(Duration::from_secs(5))?.is_none() {
        ponger.stop(Duration::from_secs(1))?;
    }
    Ok(StressRow {
        rate_hz,
        transport: transport.into(),
        trials: 1,
        cycles: report.cycles,
        misses: report.misses,
        miss_rate: report.misses as f64 / report.cycles.max(1) as f64,
        late: report.late,
        round_trip: report.round_trip,
    })
}

fn bridge_run(rate_hz: f64, spec: &StressSpec, lockstep: bool, trial: usize, viz: bool) -> Result<run::RunSummary> {
    let tag =
        if lockstep { "lockstep".to_string() } else { format!("{rate_hz}-{trial}{}", if viz { "-viz" } else { "" }) };
    let run = RunSpec {
        namespace: format!("stress-{}-{}", std::process::id(), tag.replace('.', "_")),
        dir: spec.dir.join(format!("bridge-{tag}")),
        rate_hz,
        duration_s: spec.duration_s,
        wait: spec.wait.clone(),
        freq_hz: 20.0,
        amplitude_mm: 0.18,
        controller_args: ["--mode", "passive", "--torque-nm", "1"].iter().map(|s| s.to_string()).collect(),
        plant_args: if lockstep { vec!["--lockstep".into()] } else { vec![] },
        viz_args: viz
            .then(|| vec!["--save".to_string(), spec.dir.join(format!("viz-{tag}.rrd")).display().to_string()]),
    };
    run::run(&run)
}

/// The element-wise median of trials of one measurement.
fn median(trials: &[StressRow]) -> StressRow {
    fn mid<T: Copy + PartialOrd>(mut v: Vec<T>) -> T {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        v[v.len() / 2]
    }
    let first = &trials[0];
    let pick = |f: fn(&StressRow) -> u64| mid(trials.iter().map(f).collect());
    let p = |f: fn(&Percentiles) -> u64| mid(trials.iter().map(|t| f(&t.round_trip)).collect());
    StressRow {
        rate_hz: first.rate_hz,
        transport: first.transport.clone(),
        trials: trials.len(),
        cycles: first.cycles,
        misses: pick(|t| t.misses),
        miss_rate: mid(trials.iter().map(|t| t.miss_rate).collect()),
        late: pick(|t| t.late),
        round_trip: Percentiles {
            count: p(|q| q.count),
            min: p(|q| q.min),
            p50: p(|q| q.p50),
            p90: p(|q| q.p90),
            p99: p(|q| q.p99),
            p999: p(|q| q.p999),
            p9999: p(|q| q.p9999),
            max: p(|q| q.max),
            mean: mid(trials.iter().map(|t| t.round_trip.mean).collect()),
        },
    }
}

/// Runs every measurement.
pub fn stress(spec: &StressSpec) -> Result<StressReport> {
    std::fs::create_dir_all(&spec.dir).with_context(|| format!("creating {}", spec.dir.display()))?;
    let mut rows = Vec::new();
    let mut ratios = Vec::new();
    let mut viz_effect = Vec::new();
    for &rate in &spec.rates {
        let tag = format!("{rate}").replace('.', "_");
        let _load = if spec.load_cpu {
            Some(Load::start((spec.duration_s * 3.0 + 10.0) * spec.repeat as f64, &spec.dir)?)
        } else {
            None
        };
        let (mut bridges, mut ioxs, mut raws, mut vizs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let row = |b: &run::RunSummary, transport: &str| StressRow {
            rate_hz: rate,
            transport: transport.into(),
            trials: 1,
            cycles: b.cycles,
            misses: b.deadline_misses,
            miss_rate: b.miss_rate,
            late: b.late_commands,
            round_trip: b.latency_ns.round_trip,
        };
        for trial in 0..spec.repeat.max(1) {
            let b = bridge_run(rate, spec, false, trial, false)?;
            if !b.accounting.accounted {
                anyhow::bail!("the bridge run at {rate} Hz does not account for every sample; see {}", b.dir);
            }
            bridges.push(row(&b, "bridge"));
            if spec.with_viz {
                let v = bridge_run(rate, spec, false, trial, true)?;
                if !v.accounting.accounted {
                    anyhow::bail!(
                        "the bridge run with viz at {rate} Hz does not account for every sample; see {}",
                        v.dir
                    );
                }
                vizs.push(row(&v, "bridge+viz"));
            }
            if spec.baseline {
                ioxs.push(baseline("iceoryx2", rate, spec, &format!("{tag}-{trial}"))?);
                raws.push(baseline("raw", rate, spec, &format!("{tag}-{trial}"))?);
            }
        }
        let bridge = median(&bridges);
        if spec.with_viz {
            let v = median(&vizs);
            let r = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
            viz_effect.push(VizEffect {
                rate_hz: rate,
                miss_rate_ratio: r(v.miss_rate, bridge.miss_rate),
                p99_ratio: r(v.round_trip.p99 as f64, bridge.round_trip.p99 as f64),
            });
            rows.push(v);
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
            rows.extend([bridge, iox, raw]);
        } else {
            rows.push(bridge);
        }
    }
    let lockstep = {
        let _load = if spec.load_cpu { Some(Load::start(spec.duration_s + 10.0, &spec.dir)?) } else { None };
        bridge_run(10_000.0, spec, true, 0, false)?.lockstep_steps_per_s
    };
    Ok(StressReport {
        machine: machine(),
        wait: spec.wait.clone(),
        load: if spec.load_cpu { "cpu".into() } else { "none".into() },
        duration_s: spec.duration_s,
        rows,
        ratios,
        viz_effect,
        lockstep_steps_per_s: lockstep,
    })
}

/// The table `hil stress` prints.
pub fn print(r: &StressReport) {
    let m = &r.machine;
    println!(
        "machine: {} CPUs, {}, kernel {}; wait {}, load {}, {} s per trial, median of {} trial(s)",
        m.cpus,
        m.cpu_model,
        m.kernel,
        r.wait,
        r.load,
        r.duration_s,
        r.rows.first().map_or(0, |row| row.trials)
    );
    println!(
        "{:>8} {:<9} {:>9} {:>7} {:>9} {:>8} {:>8} {:>9} {:>9} {:>9}",
        "rate_hz", "loop", "cycles", "misses", "miss_rate", "p50_us", "p99_us", "p99.9_us", "p99.99_us", "max_us"
    );
    let us = |ns: u64| ns as f64 * 1e-3;
    for row in &r.rows {
        let p = &row.round_trip;
        println!(
            "{:>8} {:<9} {:>9} {:>7} {:>9.2e} {:>8.2} {:>8.2} {:>9.2} {:>9.2} {:>9.2}",
            row.rate_hz,
            row.transport,
            row.cycles,
            row.misses,
            row.miss_rate,
            us(p.p50),
            us(p.p99),
            us(p.p999),
            us(p.p9999),
            us(p.max)
        );
    }
    for q in &r.ratios {
        println!(
            "{:>8} Hz: bridge/iceoryx2 p50 x{:.2}, p99 x{:.2}; bridge/raw p50 x{:.2}; miss rate bridge - raw {:+.2e}",
            q.rate_hz,
            q.p50_bridge_over_iceoryx2,
            q.p99_bridge_over_iceoryx2,
            q.p50_bridge_over_raw,
            q.miss_rate_bridge_minus_raw
        );
    }
    for v in &r.viz_effect {
        println!(
            "{:>8} Hz: with viz attached / without: miss rate x{:.2}, round-trip p99 x{:.2}",
            v.rate_hz, v.miss_rate_ratio, v.p99_ratio
        );
    }
    if let Some(s) = r.lockstep_steps_per_s {
        println!("lock-step across the processes: {s:.0} steps/s");
    }
}

/// The ponger of a baseline (`hil pong`, started by `hil stress`).
pub fn pong(transport: &str, namespace: &str) -> Result<u64> {
    let ns = Namespace::new(namespace)?;
    let timeout = 30_000_000_000;
    Ok(match transport {
        "raw" => stress::pong(&mut RawSide::open(&ns, false, timeout)?, timeout)?,
        "iceoryx2" => {
            stress::pong(&mut Iceoryx2Side::<Command, SensorSample>::open(&ns, "pong", "pong", "ping")?, timeout)?
        }
        other => anyhow::bail!("unknown transport `{other}` (iceoryx2 or raw)"),
    })
}

/// Where a stress run leaves its files by default.
pub fn default_dir() -> PathBuf {
    PathBuf::from("runs").join(format!("stress-{}", launch::utc_stamp()))
}
