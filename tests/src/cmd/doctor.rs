//! `hil doctor`: the checks and the probe run, the report printed and written; exit 1 when the
//! machine is not fit for the rate.

use anyhow::{Result, bail};
use bridge::pacing::WaitMode;
use bridge_runtime::rt::RtOptions;

use super::ReportFiles;
use crate::doctor::{self, DoctorReport, Readings, status_name};

/// `hil doctor`.
#[derive(Debug, Clone, clap::Args)]
pub struct DoctorArgs {
    /// The loop's rate to judge the machine for, Hz.
    #[arg(long, default_value_t = 10_000.0, value_parser = bridge_runtime::cli::tick_rate_hz)]
    pub rate_hz: f64,
    /// How long the timing probe wakes at that rate, s.
    #[arg(long, default_value_t = 10.0, value_parser = bridge_runtime::cli::duration_s)]
    pub duration_s: f64,
    /// The wait mode probed, as the loop's `--wait` (spin: the plant and controller each take a
    /// CPU).
    #[arg(long, value_enum, default_value_t = bridge::pacing::WaitMode::Spin)]
    pub wait: bridge::pacing::WaitMode,
    /// Pin the probe to this CPU, as `--plant-cpu` pins the plant.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Probe under SCHED_FIFO at this priority, 1 to 99, as `--rt-priority`.
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    pub rt_priority: Option<i32>,
    /// First remove what dead nodes left in shared memory, in every domain (as each domain's
    /// next node would).
    #[arg(long)]
    pub clean: bool,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub report: ReportFiles,
}

/// Runs it.
pub fn main(a: &DoctorArgs) -> Result<()> {
    // With spin, the plant and the controller each keep a CPU busy.
    let spinning = if a.wait == WaitMode::Spin { 2 } else { 0 };
    let mut checks = doctor::checks::checks(&Readings::read(), a.rate_hz, spinning);
    if a.clean {
        clean();
    }
    let domains = bridge_runtime::machine::domains_on_machine();
    checks.extend([doctor::bench::other_loops(&domains, None), doctor::bench::stale_files(&domains)]);
    checks.push(doctor::bench::iceoryx2_config());
    checks.push(doctor::bench::loop_cpus(&bridge_runtime::rt::allowed_cpus(), a.cpu));
    let period_ns = (1e9 / a.rate_hz).round() as u64;
    let periods = (a.duration_s * a.rate_hz).round().max(1.0) as u64;
    println!("probing the bench's pacing ({}) at {} Hz for {} s ...", a.wait, a.rate_hz, a.duration_s);
    let rt = RtOptions { cpu: a.cpu, rt_priority: a.rt_priority, lock_memory: false };
    let (probe, notes) = doctor::probe::probe(period_ns, periods, a.wait, &rt);
    let v = doctor::verdict(a.rate_hz, &checks, &probe);
    println!("and cyclictest beside it, where it is installed ...");
    let cyclictest = doctor::cyclictest::run(period_ns, periods, a.cpu, a.rt_priority).unwrap_or_else(|e| {
        println!("      cyclictest: {e}");
        None
    });
    let (verdict, fit, near_threshold) = (v.text, v.fit, v.near_threshold);
    let report = DoctorReport { rate_hz: a.rate_hz, checks, probe, cyclictest, verdict, fit, near_threshold, notes };
    print(&report);
    a.report.write(&report, || report.junit())?;
    if !report.fit {
        bail!("{}", report.verdict);
    }
    Ok(())
}

/// `--clean`: what dead nodes left in every domain, removed as each domain's next node would.
fn clean() {
    for d in bridge_runtime::machine::domains_on_machine() {
        match bridge_runtime::machine::clean_domain(&d.domain) {
            Ok(nodes) => {
                for n in nodes {
                    println!("clean: {} (pid {}, domain {}): {}", n.name, n.pid, d.domain, n.state);
                }
            }
            Err(e) => println!("clean: domain {}: {e}", d.domain),
        }
    }
}

fn print(r: &DoctorReport) {
    for c in &r.checks {
        println!("{:<5} {:<22} {}", status_name(c.status), c.name, c.detail);
        if let Some(fix) = c.fix.as_ref().filter(|_| c.status != doctor::Status::Pass) {
            println!("{:<28} fix: {fix}", "");
        }
    }
    for n in &r.notes {
        println!("      probe: {n}");
    }
    let p = &r.probe;
    println!(
        "probe ({}, {} periods): wake-up late by p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; {:.2e} of the periods missed",
        p.wait, p.periods, p.p50_us, p.p99_us, p.p999_us, p.max_us, p.miss_share
    );
    match &r.cyclictest {
        Some(c) => println!(
            "cyclictest (same interval, priority and CPU): p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; {:.2e} of the periods missed",
            c.p50_us, c.p99_us, c.p999_us, c.max_us, c.miss_share
        ),
        None => println!("cyclictest: not installed (Debian: apt install rt-tests)"),
    }
    println!("verdict: {}", r.verdict);
}
