//! One trial of each loop: the bridge (plant and controller processes), the bare iceoryx2 and
//! raw shared-memory baselines; the competing load; the median of trials.

use std::time::Duration;

use anyhow::{Context, Result};
use bridge::summary::Percentiles;
use bridge::{Command, Namespace, SensorSample};
use clap::ValueEnum;

use super::baseline::iceoryx2::Iceoryx2Side;
use super::baseline::raw::RawSide;
use super::baseline::{self as pingpong, Transport};
use super::{Machine, StressRow, StressSpec};
use crate::cmd;
use crate::cmd::baseline::{BurnArgs, PongArgs};
use crate::launch::Proc;
use crate::session::{self, ControllerSpec};
use crate::spec::{LoopTransport, RunSpec};

pub(super) fn machine() -> Machine {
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
pub(super) struct Load(Vec<Proc>);

impl Load {
    pub fn start(seconds: f64, dir: &std::path::Path) -> Result<Self> {
        let hil = std::env::current_exe().context("locating hil")?;
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let procs = (0..cpus)
            .map(|i| {
                let args = cmd::self_args(cmd::BURN, &BurnArgs { seconds })?;
                Proc::spawn("load", &hil, &args, &dir.join(format!("load{i}.log")))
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

/// The ponger of a baseline, a process of its own (pinned to `cpu`, if given).
fn ponger(transport: Transport, ns: &Namespace, log: &std::path::Path, cpu: Option<usize>) -> Result<Proc> {
    let hil = std::env::current_exe().context("locating hil")?;
    let args = cmd::self_args(cmd::PONG, &PongArgs { transport, namespace: ns.clone(), cpu })?;
    Proc::spawn("ponger", &hil, &args, log)
}

pub(super) fn baseline(transport: Transport, rate_hz: f64, spec: &StressSpec, tag: &str) -> Result<StressRow> {
    let name = transport.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default();
    let ns = Namespace::new(&format!("stress-{}-{tag}-{name}", std::process::id()))?;
    let mut ponger = ponger(transport, &ns, &spec.dir.join(format!("pong-{tag}-{name}.log")), None)?;
    let ticks = (spec.duration_s * rate_hz).round() as u64;
    let timeout = 20_000_000_000;
    let report = match transport {
        Transport::Raw => pingpong::ping(&mut RawSide::open(&ns, true, timeout)?, rate_hz, ticks, timeout)?,
        Transport::Iceoryx2 => pingpong::ping(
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
        transport: name,
        trials: 1,
        cycles: report.cycles,
        misses: report.misses,
        stalled_ticks: 0,
        miss_rate: report.misses as f64 / report.cycles.max(1) as f64,
        late: report.late,
        controller_compute_p50_ns: None,
        round_trip: report.round_trip,
    })
}

/// The lock-step ceiling: a bare iceoryx2 back-to-back ping-pong of `steps` round trips of the
/// bridge's payloads, its ponger a process of its own, the two on lock-step's CPUs
/// `(plant, controller)` where it was pinned; round trips per second.
pub(super) fn back_to_back(
    steps: u64,
    spec: &StressSpec,
    (ping_cpu, pong_cpu): (Option<usize>, Option<usize>),
) -> Result<f64> {
    let ns = Namespace::new(&format!("stress-{}-back-to-back", std::process::id()))?;
    let mut ponger = ponger(Transport::Iceoryx2, &ns, &spec.dir.join("pong-back-to-back.log"), pong_cpu)?;
    let timeout = 20_000_000_000;
    let rate = std::thread::scope(|s| {
        s.spawn(|| {
            // Pins this thread only: hil's own stay where they were.
            bridge_runtime::rt::apply(&bridge_runtime::rt::RtOptions { cpu: ping_cpu, ..Default::default() });
            let mut side = Iceoryx2Side::<SensorSample, Command>::open(&ns, "ping", "ping", "pong")?;
            pingpong::ping_back_to_back(&mut side, steps, timeout)
        })
        .join()
        .map_err(|_| anyhow::anyhow!("the back-to-back pinger panicked"))?
    })?;
    if ponger.wait_timeout(Duration::from_secs(5))?.is_none() {
        ponger.stop(Duration::from_secs(1))?;
    }
    Ok(rate)
}

/// The bridge's run of one trial; `relayed`: with the controller in a domain of its own, joined
/// by two relays over mutual TLS on 127.0.0.1.
pub(super) fn bridge_spec(
    rate_hz: f64,
    spec: &StressSpec,
    lockstep: bool,
    relayed: bool,
    tag: &str,
) -> Result<RunSpec> {
    let controller = spec.under_test.or(ControllerSpec::Ours {
        mode: controller::cli::ModeArgs::from_mode(&controller::Mode::Passive { torque_nm: 1.0 }),
        cpu: spec.controller_cpu,
    })?;
    let namespace = format!("stress-{}-{}", std::process::id(), tag.replace('.', "_"));
    let mut run = RunSpec::for_sweep(&namespace, spec.dir.join(format!("bridge-{tag}")), &controller)?;
    (run.rate_hz, run.duration_s, run.wait, run.lockstep) = (rate_hz, spec.duration_s, spec.wait.into(), lockstep);
    (run.placement.plant_cpu, run.placement.no_pin) = (spec.plant_cpu, spec.no_pin);
    run.transport = if relayed { LoopTransport::Zenoh } else { LoopTransport::Local };
    Ok(run)
}

pub(super) fn bridge_run(
    rate_hz: f64,
    spec: &StressSpec,
    lockstep: bool,
    relayed: bool,
    trial: usize,
) -> Result<session::RunSummary> {
    let tag = match (lockstep, relayed) {
        (true, _) => format!("lockstep-{trial}"),
        (false, false) => format!("{rate_hz}-{trial}"),
        (false, true) => format!("zenoh-{rate_hz}-{trial}"),
    };
    session::run(&bridge_spec(rate_hz, spec, lockstep, relayed, &tag)?.prepare()?.launch)
}

/// Our adaptive law, native, in the run a trial of an FMU under test has (`native` rows: what
/// an FMU's step costs beside ours).
pub(super) fn native_run(rate_hz: f64, spec: &StressSpec, trial: usize) -> Result<session::RunSummary> {
    let mut run = bridge_spec(rate_hz, spec, false, false, &format!("native-{rate_hz}-{trial}"))?;
    (run.under_test, run.controller) = (crate::spec::UnderTest::default(), RunSpec::defaults()?.controller);
    run.placement.controller_cpu = spec.controller_cpu;
    session::run(&run.prepare()?.launch)
}

/// The element-wise median of trials of one measurement.
pub(super) fn median(trials: &[StressRow]) -> StressRow {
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
        stalled_ticks: pick(|t| t.stalled_ticks),
        miss_rate: mid(trials.iter().map(|t| t.miss_rate).collect()),
        late: pick(|t| t.late),
        controller_compute_p50_ns: {
            let known: Vec<u64> = trials.iter().filter_map(|t| t.controller_compute_p50_ns).collect();
            (!known.is_empty()).then(|| mid(known))
        },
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
