//! The knobs a real-time loop depends on, read from `/proc` and `/sys` ([`Readings`]), each
//! judged for a loop at a rate ([`checks`]): pass, warn, fail or skip, what it means, and the
//! command or setting that fixes it.

use std::path::Path;

use serde::{Deserialize, Serialize};

/// A check's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Fit.
    Pass,
    /// Works, with a cost to the loop's timing.
    Warn,
    /// Figures taken here would be the machine's, not the loop's.
    Fail,
    /// Not applicable here, or not readable.
    Skip,
}

/// One check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Check {
    /// Its name (`preempt_rt`, `cpus`, ...).
    pub name: String,
    /// Its outcome.
    pub status: Status,
    /// What was found, and what it means for the loop.
    pub detail: String,
    /// What fixes it (saying where it needs root or a reboot), if anything is to fix.
    pub fix: Option<String>,
}

impl Check {
    fn new(name: &str, status: Status, detail: String, fix: Option<&str>) -> Self {
        Self { name: name.into(), status, detail, fix: fix.map(str::to_string) }
    }
}

/// What the checks read, as text (`None`: not there or not readable).
#[derive(Debug, Clone, Default)]
pub struct Readings {
    /// `/sys/kernel/realtime`.
    pub realtime: Option<String>,
    /// `/proc/sys/kernel/version` (uname -v).
    pub kernel_version: Option<String>,
    /// `/sys/devices/system/cpu/isolated`.
    pub isolated: Option<String>,
    /// `/proc/cmdline`.
    pub cmdline: Option<String>,
    /// Each online CPU's `cpufreq/scaling_governor`, where there is one.
    pub governors: Vec<String>,
    /// `/proc/sys/kernel/sched_rt_runtime_us`.
    pub rt_runtime_us: Option<String>,
    /// `/sys/devices/system/cpu/smt/active`.
    pub smt_active: Option<String>,
    /// `/sys/kernel/mm/transparent_hugepage/enabled`.
    pub thp: Option<String>,
    /// Whether `/dev/cpu_dma_latency` exists.
    pub cpu_dma_latency: bool,
    /// RLIMIT_RTPRIO's soft limit, and whether the process is root.
    pub rtprio: (u64, bool),
    /// RLIMIT_MEMLOCK's soft limit, bytes (u64::MAX: unlimited).
    pub memlock_bytes: u64,
    /// Whether an `irqbalance` process runs.
    pub irqbalance: bool,
    /// CPUs online.
    pub cpus: usize,
}

/// The largest file read, bytes.
const MAX_READ_BYTES: u64 = 64 << 10;

fn read(path: &str) -> Option<String> {
    bridge_runtime::files::read_capped(Path::new(path), MAX_READ_BYTES).ok().map(|s| s.trim().to_string())
}

fn soft_limit(resource: libc::__rlimit_resource_t) -> u64 {
    let mut r = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit fills the rlimit it is given.
    let rc = unsafe { libc::getrlimit(resource, &mut r) };
    if rc != 0 { 0 } else { r.rlim_cur }
}

impl Readings {
    /// This machine's.
    pub fn read() -> Self {
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let governors = (0..cpus)
            .filter_map(|c| read(&format!("/sys/devices/system/cpu/cpu{c}/cpufreq/scaling_governor")))
            .collect();
        let irqbalance = std::fs::read_dir("/proc")
            .into_iter()
            .flatten()
            .flatten()
            .any(|e| read(&format!("{}/comm", e.path().display())).is_some_and(|c| c == "irqbalance"));
        Self {
            realtime: read("/sys/kernel/realtime"),
            kernel_version: read("/proc/sys/kernel/version"),
            isolated: read("/sys/devices/system/cpu/isolated"),
            cmdline: read("/proc/cmdline"),
            governors,
            rt_runtime_us: read("/proc/sys/kernel/sched_rt_runtime_us"),
            smt_active: read("/sys/devices/system/cpu/smt/active"),
            thp: read("/sys/kernel/mm/transparent_hugepage/enabled"),
            cpu_dma_latency: Path::new("/dev/cpu_dma_latency").exists(),
            // SAFETY: geteuid has no arguments and cannot fail.
            rtprio: (soft_limit(libc::RLIMIT_RTPRIO), unsafe { libc::geteuid() } == 0),
            memlock_bytes: soft_limit(libc::RLIMIT_MEMLOCK),
            irqbalance,
            cpus,
        }
    }
}

/// The machine's checks for a loop whose processes spin (`spinning` of them) at `rate_hz`.
pub fn checks(r: &Readings, rate_hz: f64, spinning: usize) -> Vec<Check> {
    let mut c = vec![kernel(r), isolation(r), governor(r)];
    c.extend([rt_throttling(r), limits(r), smt(r), thp(r), irqbalance(r)]);
    c.push(if r.cpu_dma_latency {
        Check::new(
            "cpu_dma_latency",
            Status::Pass,
            "/dev/cpu_dma_latency is there (C-states can be held off)".into(),
            None,
        )
    } else {
        Check::new("cpu_dma_latency", Status::Skip, "no /dev/cpu_dma_latency".into(), None)
    });
    c.push(cpus(r.cpus, rate_hz, spinning));
    c
}

fn kernel(r: &Readings) -> Check {
    let version = r.kernel_version.clone().unwrap_or_default();
    if r.realtime.as_deref() == Some("1") || version.contains("PREEMPT_RT") {
        return Check::new("preempt_rt", Status::Pass, format!("a PREEMPT_RT kernel ({version})"), None);
    }
    let detail = format!(
        "not a PREEMPT_RT kernel ({version}): wake-ups wait behind the kernel's non-preemptible sections, milliseconds at worst"
    );
    let fix = "boot a PREEMPT_RT kernel (Debian: apt install linux-image-rt-amd64; root and a reboot)";
    Check::new("preempt_rt", Status::Warn, detail, Some(fix))
}

fn isolation(r: &Readings) -> Check {
    let isolated = r.isolated.clone().unwrap_or_default();
    let cmdline = r.cmdline.clone().unwrap_or_default();
    let has = |k: &str| cmdline.split_whitespace().any(|w| w.starts_with(k));
    if !isolated.is_empty() {
        let extra = ["nohz_full=", "rcu_nocbs="].iter().filter(|k| !has(k)).copied().collect::<Vec<_>>();
        let detail = format!(
            "CPUs {isolated} isolated; without {}",
            if extra.is_empty() { "nothing".into() } else { extra.join(", ") }
        );
        let status = if extra.is_empty() { Status::Pass } else { Status::Warn };
        let fix = (!extra.is_empty()).then_some(
            "add nohz_full= and rcu_nocbs= for the isolated CPUs to the kernel command line (root and a reboot)",
        );
        return Check::new("isolated_cpus", status, detail, fix);
    }
    let detail = "no isolated CPU: the loop shares its CPUs with every other task and the timer tick".into();
    let fix = "isolcpus=N nohz_full=N rcu_nocbs=N on the kernel command line (root and a reboot), then pin the loop there (--plant-cpu N)";
    Check::new("isolated_cpus", Status::Warn, detail, Some(fix))
}

fn governor(r: &Readings) -> Check {
    if r.governors.is_empty() {
        return Check::new("cpufreq_governor", Status::Skip, "no cpufreq (a VM, or a fixed clock)".into(), None);
    }
    let slow: Vec<&String> = r.governors.iter().filter(|g| *g != "performance").collect();
    if slow.is_empty() {
        return Check::new("cpufreq_governor", Status::Pass, "every CPU on `performance`".into(), None);
    }
    let detail =
        format!("governors {:?}: the clock ramps up after an idle spell, slowing the first ticks after it", slow);
    Check::new("cpufreq_governor", Status::Warn, detail, Some("cpupower frequency-set -g performance (root)"))
}

fn limits(r: &Readings) -> Check {
    let (rtprio, root) = r.rtprio;
    if root {
        let detail = "root: SCHED_FIFO and memory locking allowed whatever the limits".into();
        return Check::new("rlimits", Status::Pass, detail, None);
    }
    let memlock_ok = r.memlock_bytes == u64::MAX || r.memlock_bytes >= 1 << 30;
    if rtprio > 0 && memlock_ok {
        return Check::new("rlimits", Status::Pass, "SCHED_FIFO and memory locking allowed".into(), None);
    }
    let detail = format!(
        "RLIMIT_RTPRIO {rtprio}, RLIMIT_MEMLOCK {} KiB: --rt-priority or --mlock may be refused",
        r.memlock_bytes / 1024
    );
    let fix = "/etc/security/limits.conf: `<user> - rtprio 99` and `<user> - memlock unlimited` (root; a new login)";
    Check::new("rlimits", Status::Warn, detail, Some(fix))
}

fn rt_throttling(r: &Readings) -> Check {
    match r.rt_runtime_us.as_deref() {
        None => Check::new("rt_throttling", Status::Skip, "sched_rt_runtime_us not readable".into(), None),
        Some("-1") => Check::new("rt_throttling", Status::Pass, "no RT throttling".into(), None),
        Some(v) => {
            let detail = format!(
                "sched_rt_runtime_us = {v}: a SCHED_FIFO loop (--rt-priority) is stopped for the rest of each second after {v} µs"
            );
            Check::new("rt_throttling", Status::Warn, detail, Some("sysctl -w kernel.sched_rt_runtime_us=-1 (root)"))
        }
    }
}

fn smt(r: &Readings) -> Check {
    if r.smt_active.as_deref() != Some("1") {
        return Check::new("smt", Status::Pass, "SMT off or absent".into(), None);
    }
    let fix = "echo off > /sys/devices/system/cpu/smt/control, or `nosmt` on the kernel command line (root)";
    Check::new("smt", Status::Warn, "SMT on: a CPU's sibling thread shares its core with the loop".into(), Some(fix))
}

fn thp(r: &Readings) -> Check {
    let setting = r.thp.clone().unwrap_or_default();
    if !setting.contains("[always]") {
        return Check::new("transparent_hugepages", Status::Pass, setting, None);
    }
    let detail = "transparent huge pages `always`: the kernel may stall a task to compact memory".into();
    let fix = "echo madvise > /sys/kernel/mm/transparent_hugepage/enabled (root)";
    Check::new("transparent_hugepages", Status::Warn, detail, Some(fix))
}

fn irqbalance(r: &Readings) -> Check {
    if !r.irqbalance {
        return Check::new("irqbalance", Status::Pass, "no irqbalance".into(), None);
    }
    let detail = "irqbalance runs: it may move interrupts onto the loop's CPUs".into();
    let fix = "systemctl stop irqbalance, or IRQBALANCE_BANNED_CPUS for the loop's CPUs (root)";
    Check::new("irqbalance", Status::Warn, detail, Some(fix))
}

/// `cpus` CPUs online for `spinning` processes that spin, at `rate_hz`, in words: what the run
/// can expect and what to do.
pub fn cpus(n: usize, rate_hz: f64, spinning: usize) -> Check {
    let who = if spinning == 2 { " (the plant and the controller, one CPU each)" } else { "" };
    let detail = format!("{n} CPUs for {spinning} processes that spin at {rate_hz} Hz{who}");
    if n < spinning {
        let fix = "fewer spinning processes (--wait block) or a machine with more CPUs";
        return Check::new("cpus", Status::Fail, format!("{detail}: they take turns on a CPU, every tick"), Some(fix));
    }
    if n == spinning {
        let fix = "a CPU more than the spinning processes, or --wait block where viz or a relay runs too";
        let detail = format!(
            "{detail}: none is left for the system, whose stalls become missed ticks (expect about 1 % \
             at 10 kHz on a 2-vCPU virtual machine)"
        );
        return Check::new("cpus", Status::Warn, detail, Some(fix));
    }
    Check::new("cpus", Status::Pass, detail, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(c: &[Check], name: &str) -> Status {
        c.iter().find(|c| c.name == name).map(|c| c.status).unwrap_or(Status::Skip)
    }

    #[test]
    fn a_tuned_machine_passes_and_an_untuned_one_is_told_what_to_fix() {
        let tuned = Readings {
            realtime: Some("1".into()),
            isolated: Some("2-3".into()),
            cmdline: Some("isolcpus=2-3 nohz_full=2-3 rcu_nocbs=2-3".into()),
            governors: vec!["performance".into(); 4],
            rt_runtime_us: Some("-1".into()),
            smt_active: Some("0".into()),
            thp: Some("always [madvise] never".into()),
            cpu_dma_latency: true,
            rtprio: (99, false),
            memlock_bytes: u64::MAX,
            cpus: 4,
            ..Readings::default()
        };
        let c = checks(&tuned, 10_000.0, 2);
        assert!(c.iter().all(|c| c.status == Status::Pass), "{c:#?}");
        let untuned = Readings {
            cpus: 2,
            governors: vec!["powersave".into()],
            smt_active: Some("1".into()),
            rt_runtime_us: Some("950000".into()),
            ..Readings::default()
        };
        let c = checks(&untuned, 10_000.0, 2);
        for name in ["preempt_rt", "isolated_cpus", "cpufreq_governor", "rt_throttling", "rlimits", "smt", "cpus"] {
            assert_eq!(status(&c, name), Status::Warn, "{name}: {c:#?}");
        }
        assert!(c.iter().filter(|c| c.status == Status::Warn).all(|c| c.fix.is_some()), "{c:#?}");
        assert_eq!(status(&checks(&Readings { cpus: 1, ..untuned }, 10_000.0, 2), "cpus"), Status::Fail);
    }
}
