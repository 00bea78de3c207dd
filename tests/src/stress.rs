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
    /// Also measure what viz costs the loop: one long run per rate with viz attached and
    /// detached in alternating windows ([`measure_viz_effect`]).
    pub with_viz: bool,
    /// Windows of that run (half with viz attached).
    pub viz_windows: usize,
    /// Length of a window, s.
    pub viz_window_s: f64,
    /// viz's `--priority`.
    pub viz_priority: String,
    /// Pin the bridge's plant to this CPU.
    pub plant_cpu: Option<usize>,
    /// Pin the bridge's controller to this CPU.
    pub controller_cpu: Option<usize>,
    /// Pin viz to this CPU.
    pub viz_cpu: Option<usize>,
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

/// The loop with viz attached against detached, in one run: the run's windows alternate (off,
/// on, off, ...), and the ticks of the first [`VIZ_SETTLE_S`] after each attach or detach are
/// left out of both. The off windows split into two halves (alternate ones) give the same
/// ratios for two sets of windows that differ in nothing: the noise floor of the measurement.
#[derive(Debug, Clone, Serialize)]
pub struct VizEffect {
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// viz's priority.
    pub viz_priority: String,
    /// Windows with viz detached.
    pub windows_off: usize,
    /// Windows with viz attached.
    pub windows_on: usize,
    /// Length of a window, s.
    pub window_s: f64,
    /// The ticks counted with viz detached (from the tick log, which does not know late
    /// answers: `late` is 0 in both arms).
    pub off: StressRow,
    /// The ticks counted with viz attached.
    pub on: StressRow,
    /// Miss rate attached / detached.
    pub miss_rate_ratio: f64,
    /// Its 90 % bootstrap interval (windows resampled).
    pub miss_rate_ratio_ci90: [f64; 2],
    /// Round-trip p99 attached / detached.
    pub p99_ratio: f64,
    /// Its 90 % bootstrap interval.
    pub p99_ratio_ci90: [f64; 2],
    /// Miss rate of one half of the off windows / the other half (no viz in either).
    pub noise_floor_miss_rate_ratio: f64,
    /// Round-trip p99 of one half of the off windows / the other half.
    pub noise_floor_p99_ratio: f64,
    /// Samples viz received, over its attached windows.
    pub viz_samples_received: u64,
    /// Samples viz lost (fell behind), over its attached windows.
    pub viz_samples_lost: u64,
}

/// Ticks within this long after viz is attached or detached are not counted.
pub const VIZ_SETTLE_S: f64 = 1.0;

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

fn bridge_spec(rate_hz: f64, spec: &StressSpec, lockstep: bool, tag: &str) -> RunSpec {
    RunSpec {
        namespace: format!("stress-{}-{}", std::process::id(), tag.replace('.', "_")),
        dir: spec.dir.join(format!("bridge-{tag}")),
        rate_hz,
        duration_s: spec.duration_s,
        wait: spec.wait.clone(),
        freq_hz: 20.0,
        amplitude_mm: 0.18,
        controller_args: ["--mode", "passive", "--torque-nm", "1"]
            .iter()
            .map(|s| s.to_string())
            .chain(spec.controller_cpu.iter().flat_map(|c| ["--cpu".to_string(), c.to_string()]))
            .collect(),
        plant_args: if lockstep { vec!["--lockstep".into()] } else { vec![] }
            .into_iter()
            .chain(spec.plant_cpu.iter().flat_map(|c| ["--cpu".to_string(), c.to_string()]))
            .collect(),
        viz_args: None,
    }
}

fn bridge_run(rate_hz: f64, spec: &StressSpec, lockstep: bool, trial: usize) -> Result<run::RunSummary> {
    let tag = if lockstep { "lockstep".to_string() } else { format!("{rate_hz}-{trial}") };
    run::run(&bridge_spec(rate_hz, spec, lockstep, &tag))
}

/// One arm's ticks, window by window: (ticks, misses, on-time round trips in ns).
type Windows = Vec<(u64, u64, Vec<u32>)>;

/// Runs the loop once with viz attached in every other window, and compares the windows.
pub fn measure_viz_effect(rate_hz: f64, spec: &StressSpec) -> Result<VizEffect> {
    let windows = spec.viz_windows.max(4);
    let window_ns = (spec.viz_window_s * 1e9) as u64;
    let tag = format!("{rate_hz}-viz-windows");
    let mut run_spec = bridge_spec(rate_hz, spec, false, &tag);
    run_spec.duration_s = windows as f64 * spec.viz_window_s + 2.0;
    run_spec.plant_args.push("--tick-log".into());
    let namespace = bridge::Namespace::new(&run_spec.namespace)?;
    let mut running = run::start(&run_spec)?;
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
    let settle_ns = (VIZ_SETTLE_S * 1e9) as u64;
    // (attached, first counted ns, end ns) per window, CLOCK_MONOTONIC like the plant's ticks.
    let mut spans: Vec<(bool, u64, u64)> = Vec::new();
    let mut viz: Option<Proc> = None;
    let mut viz_summaries = Vec::new();
    let start = bridge::clock::now_ns();
    for w in 0..windows {
        let begin = start + w as u64 * window_ns;
        bridge::clock::sleep_until_ns(begin);
        let attached = w % 2 == 1;
        if attached {
            let summary = run_spec.dir.join(format!("viz-{w}.json"));
            let args: Vec<String> = [
                "--namespace",
                namespace.as_str(),
                "--priority",
                &spec.viz_priority,
                "--save",
                &run_spec.dir.join(format!("viz-{w}.rrd")).display().to_string(),
                "--summary",
                &summary.display().to_string(),
            ]
            .iter()
            .map(|s| s.to_string())
            .chain(spec.viz_cpu.iter().flat_map(|c| ["--cpu".to_string(), c.to_string()]))
            .collect();
            viz = Some(Proc::spawn("viz", &launch::binary("viz")?, &args, &run_spec.dir.join(format!("viz-{w}.log")))?);
            viz_summaries.push(summary);
            // Attached means subscribed (the controller is the other subscriber).
            while probe.sensor_subscribers()? < 2 && bridge::clock::now_ns() < begin + window_ns {
                std::thread::sleep(Duration::from_millis(5));
            }
        } else if let Some(v) = viz.take() {
            stop_viz(v, &run_spec.dir)?;
        }
        // Counted from the settling time after the switch (or after a slow viz exit).
        let counted = (bridge::clock::now_ns().max(begin)) + settle_ns;
        spans.push((attached, counted, begin + window_ns));
    }
    bridge::clock::sleep_until_ns(start + windows as u64 * window_ns);
    if let Some(v) = viz.take() {
        stop_viz(v, &run_spec.dir)?;
    }
    let summary = running.finish()?;
    if !summary.accounting.accounted {
        anyhow::bail!("the run with viz windows does not account for every sample; see {}", summary.dir);
    }
    let (Some(first), Some(period)) = (summary.plant.first_tick_ns, summary.plant.period_ns) else {
        anyhow::bail!("the plant reported no schedule; see {}", summary.dir);
    };
    let path = run_spec.dir.join(plant::run::TICK_LOG);
    let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    let ticks: Vec<u32> = bytes.chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    let (off, on) = split_ticks(&ticks, first, period, &spans);
    let mut viz_received = 0;
    let mut viz_lost = 0;
    for path in &viz_summaries {
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_default())
            .with_context(|| format!("reading {}", path.display()))?;
        viz_received += v["samples_received"].as_u64().unwrap_or(0);
        viz_lost += v["samples_lost"].as_u64().unwrap_or(0);
    }
    let (miss_rate_ratio, p99_ratio) = ratios(&on, &off);
    let (miss_ci, p99_ci) = bootstrap(&on, &off, 400);
    let halves =
        |parity: usize| off.iter().enumerate().filter(|(i, _)| i % 2 == parity).map(|(_, w)| w.clone()).collect();
    let (a, b): (Windows, Windows) = (halves(0), halves(1));
    let (noise_miss, noise_p99) = ratios(&a, &b);
    Ok(VizEffect {
        rate_hz,
        viz_priority: spec.viz_priority.clone(),
        windows_off: off.len(),
        windows_on: on.len(),
        window_s: spec.viz_window_s,
        off: arm_row(rate_hz, "viz off", &off),
        on: arm_row(rate_hz, "viz on", &on),
        miss_rate_ratio,
        miss_rate_ratio_ci90: miss_ci,
        p99_ratio,
        p99_ratio_ci90: p99_ci,
        noise_floor_miss_rate_ratio: noise_miss,
        noise_floor_p99_ratio: noise_p99,
        viz_samples_received: viz_received,
        viz_samples_lost: viz_lost,
    })
}

/// Detaches viz: SIGTERM, and it must exit cleanly (its summary and recording written).
fn stop_viz(mut viz: Proc, dir: &std::path::Path) -> Result<()> {
    let status = viz.stop(Duration::from_secs(20))?;
    if !status.success() {
        anyhow::bail!("viz failed ({status}); see {}", dir.display());
    }
    Ok(())
}

/// Sorts a tick log into windows: `spans` are (viz attached, first counted ns, end ns) on the
/// plant's clock, tick k is due at `first + k·period`. Returns (detached, attached) windows.
fn split_ticks(ticks: &[u32], first: u64, period: u64, spans: &[(bool, u64, u64)]) -> (Windows, Windows) {
    let (mut off, mut on): (Windows, Windows) = (Vec::new(), Vec::new());
    for &(attached, from, to) in spans {
        let k0 = (from.saturating_sub(first).div_ceil(period) as usize).min(ticks.len());
        let k1 = ((to.saturating_sub(first) / period) as usize).clamp(k0, ticks.len());
        let counted: Vec<u32> = ticks[k0..k1].iter().copied().filter(|&t| t != plant::run::TICK_NONE).collect();
        let misses = counted.iter().filter(|&&t| t == plant::run::TICK_MISS).count() as u64;
        let on_time: Vec<u32> = counted.iter().copied().filter(|&t| t != plant::run::TICK_MISS).collect();
        let window = (counted.len() as u64, misses, on_time);
        if attached { on.push(window) } else { off.push(window) }
    }
    (off, on)
}

/// Miss rate and on-time round trips of a set of windows.
fn pooled(windows: &[&(u64, u64, Vec<u32>)]) -> (f64, Vec<u32>) {
    let ticks: u64 = windows.iter().map(|w| w.0).sum();
    let misses: u64 = windows.iter().map(|w| w.1).sum();
    let trips: Vec<u32> = windows.iter().flat_map(|w| w.2.iter().copied()).collect();
    (if ticks > 0 { misses as f64 / ticks as f64 } else { f64::NAN }, trips)
}

/// The `q` quantile of `v` (reorders it), ns.
fn quantile(v: &mut [u32], q: f64) -> u64 {
    if v.is_empty() {
        return 0;
    }
    let i = ((v.len() as f64 * q) as usize).min(v.len() - 1);
    u64::from(*v.select_nth_unstable(i).1)
}

/// (miss rate a / b, p99 a / b).
fn ratios(a: &Windows, b: &Windows) -> (f64, f64) {
    let (ra, mut ta) = pooled(&a.iter().collect::<Vec<_>>());
    let (rb, mut tb) = pooled(&b.iter().collect::<Vec<_>>());
    let r = |x: f64, y: f64| if y > 0.0 { x / y } else { f64::NAN };
    (r(ra, rb), r(quantile(&mut ta, 0.99) as f64, quantile(&mut tb, 0.99) as f64))
}

/// 90 % intervals of the two ratios, resampling each arm's windows with replacement
/// (a fixed xorshift seed: the same files give the same interval).
fn bootstrap(a: &Windows, b: &Windows, iterations: usize) -> ([f64; 2], [f64; 2]) {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n.max(1) as u64) as usize
    };
    let (mut miss, mut p99) = (Vec::new(), Vec::new());
    for _ in 0..iterations {
        let ra: Vec<&(u64, u64, Vec<u32>)> = (0..a.len()).map(|_| &a[next(a.len())]).collect();
        let rb: Vec<&(u64, u64, Vec<u32>)> = (0..b.len()).map(|_| &b[next(b.len())]).collect();
        let ((ma, mut ta), (mb, mut tb)) = (pooled(&ra), pooled(&rb));
        if mb > 0.0 {
            miss.push(ma / mb);
        }
        let (qa, qb) = (quantile(&mut ta, 0.99), quantile(&mut tb, 0.99));
        if qb > 0 {
            p99.push(qa as f64 / qb as f64);
        }
    }
    let interval = |mut v: Vec<f64>| {
        if v.is_empty() {
            return [f64::NAN, f64::NAN];
        }
        v.sort_by(f64::total_cmp);
        [v[v.len() / 20], v[v.len() - 1 - v.len() / 20]]
    };
    (interval(miss), interval(p99))
}

/// A table row for one arm.
fn arm_row(rate_hz: f64, what: &str, windows: &Windows) -> StressRow {
    let (rate, mut trips) = pooled(&windows.iter().collect::<Vec<_>>());
    let cycles: u64 = windows.iter().map(|w| w.0).sum();
    let misses: u64 = windows.iter().map(|w| w.1).sum();
    let mean =
        if trips.is_empty() { 0.0 } else { trips.iter().map(|&t| f64::from(t)).sum::<f64>() / trips.len() as f64 };
    let mut q = |x: f64| quantile(&mut trips, x);
    let round_trip = Percentiles {
        count: 0,
        min: q(0.0),
        p50: q(0.5),
        p90: q(0.9),
        p99: q(0.99),
        p999: q(0.999),
        p9999: q(0.9999),
        max: q(1.0),
        mean,
    };
    StressRow {
        rate_hz,
        transport: what.into(),
        trials: 1,
        cycles,
        misses,
        miss_rate: rate,
        late: 0,
        round_trip: Percentiles { count: trips.len() as u64, ..round_trip },
    }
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
        let (mut bridges, mut ioxs, mut raws) = (Vec::new(), Vec::new(), Vec::new());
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
            let b = bridge_run(rate, spec, false, trial)?;
            if !b.accounting.accounted {
                anyhow::bail!("the bridge run at {rate} Hz does not account for every sample; see {}", b.dir);
            }
            bridges.push(row(&b, "bridge"));
            if spec.baseline {
                ioxs.push(baseline("iceoryx2", rate, spec, &format!("{tag}-{trial}"))?);
                raws.push(baseline("raw", rate, spec, &format!("{tag}-{trial}"))?);
            }
        }
        let bridge = median(&bridges);
        if spec.with_viz {
            viz_effect.push(measure_viz_effect(rate, spec)?);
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
        bridge_run(10_000.0, spec, true, 0)?.lockstep_steps_per_s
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
        let (off, on) = (&v.off, &v.on);
        println!(
            "{:>8} Hz, one run, viz ({}) attached in {} windows of {} s and detached in {} (first {VIZ_SETTLE_S} s after each switch not counted):",
            v.rate_hz, v.viz_priority, v.windows_on, v.window_s, v.windows_off
        );
        for row in [off, on] {
            println!(
                "           {:<8} {:>8} ticks {:>6} misses ({:.2e}), round trip p50 {:.2} µs, p99 {:.2} µs, p99.9 {:.2} µs",
                row.transport,
                row.cycles,
                row.misses,
                row.miss_rate,
                us(row.round_trip.p50),
                us(row.round_trip.p99),
                us(row.round_trip.p999)
            );
        }
        println!(
            "           attached / detached: miss rate x{:.2} (90 % interval {:.2}-{:.2}), p99 x{:.2} ({:.2}-{:.2}); noise floor (detached / detached): x{:.2}, x{:.2}; viz received {} samples, lost {}",
            v.miss_rate_ratio,
            v.miss_rate_ratio_ci90[0],
            v.miss_rate_ratio_ci90[1],
            v.p99_ratio,
            v.p99_ratio_ci90[0],
            v.p99_ratio_ci90[1],
            v.noise_floor_miss_rate_ratio,
            v.noise_floor_p99_ratio,
            v.viz_samples_received,
            v.viz_samples_lost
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

#[cfg(test)]
mod tests {
    use super::*;
    use plant::run::{TICK_MISS, TICK_NONE};

    #[test]
    fn ticks_go_to_their_windows_and_the_ratios_follow() {
        // 40 ticks of 10 ns from t = 1000: window 0 (off) ticks 0-19, window 1 (on) 20-39, each
        // counted from its 5th tick.
        let mut ticks = vec![100u32; 40];
        ticks[0] = TICK_NONE;
        ticks[3] = TICK_MISS; // before the counted part of window 0
        ticks[30] = TICK_MISS;
        ticks[31] = TICK_MISS;
        ticks[32] = 400;
        let spans = [(false, 1000 + 50, 1000 + 200), (true, 1000 + 250, 1000 + 400)];
        let (off, on) = split_ticks(&ticks, 1000, 10, &spans);
        assert_eq!((off.len(), on.len()), (1, 1));
        assert_eq!((off[0].0, off[0].1), (15, 0)); // ticks 5..20
        assert_eq!((on[0].0, on[0].1), (15, 2)); // ticks 25..40
        let (miss_ratio, p99_ratio) = ratios(&on, &off);
        assert!(miss_ratio.is_nan(), "{miss_ratio}"); // no misses detached: no ratio
        assert_eq!(p99_ratio, 4.0);
        let (_, p99_interval) = bootstrap(&on, &off, 50);
        assert_eq!(p99_interval, [4.0, 4.0]); // one window per arm: every resample is the same
    }

    #[test]
    fn quantiles_are_order_statistics() {
        let mut v: Vec<u32> = (1..=100).rev().collect();
        assert_eq!(quantile(&mut v, 0.5), 51);
        assert_eq!(quantile(&mut v, 0.99), 100);
        assert_eq!(quantile(&mut v, 0.0), 1);
        assert_eq!(quantile(&mut [], 0.99), 0);
    }
}
