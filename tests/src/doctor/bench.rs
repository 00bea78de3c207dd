//! The bench's own state, in every domain on this machine: other loops alive, the files dead
//! nodes left, the iceoryx2 configuration in force, and the CPUs the loop would use with what
//! else runs on them.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use bridge_runtime::machine::DomainState;

use super::checks::{Check, Status};

/// A process taking at least this share of a CPU is named as running beside the loop.
const BUSY_SHARE: f64 = 0.2;
/// How long `loop_cpus` watches the processes' CPU time.
const WATCH: Duration = Duration::from_millis(300);
/// Most processes read from `/proc`.
const MAX_PROCS: usize = 10_000;

/// A domain as a report names it.
fn domain_name(d: &DomainState) -> String {
    d.domain.to_string()
}

/// Other loops' processes alive in any domain (their spinning takes this loop's CPUs); the nodes
/// of `own`, the run's own namespace (hil's watcher in `hil chaos`, say), are not others.
pub fn other_loops(domains: &[DomainState], own: Option<&bridge::Namespace>) -> Check {
    let own = own.map(|ns| ns.name(""));
    let mut alive = Vec::new();
    for d in domains {
        let theirs = d.nodes.iter().filter(|n| n.state == "alive");
        for n in theirs.filter(|n| own.as_ref().is_none_or(|p| !n.name.starts_with(p.as_str()))) {
            alive.push(format!("{} (pid {}, domain {})", n.name, n.pid, domain_name(d)));
        }
    }
    if alive.is_empty() {
        let detail = format!("no other loop alive in the {} domains with files here", domains.len());
        return Check { name: "other_loops".into(), status: Status::Pass, detail, fix: None };
    }
    Check {
        name: "other_loops".into(),
        status: Status::Fail,
        detail: format!("alive: {}; their processes spin on this loop's CPUs", alive.join(", ")),
        fix: Some("stop them (SIGTERM the pids) before taking figures".into()),
    }
}

/// The files dead nodes left (each domain's next node would clean them; `hil doctor --clean`
/// does it now), and files of domains with no node at all (iceoryx2 cleans those never).
pub fn stale_files(domains: &[DomainState]) -> Check {
    let mut dead = Vec::new();
    let mut orphans = Vec::new();
    for d in domains {
        let n = d.nodes.iter().filter(|n| n.state == "dead").count();
        if n > 0 {
            dead.push(format!("{} ({n} dead nodes, {} files)", domain_name(d), d.files));
        } else if d.nodes.is_empty() && d.files > d.counters {
            orphans.push(format!("{} ({} files, no node)", domain_name(d), d.files - d.counters));
        }
    }
    let (files, bytes) = domains.iter().fold((0, 0), |(f, b), d| (f + d.files, b + d.bytes));
    let all = format!("{files} files ({} KiB) in {} domains", bytes / 1024, domains.len());
    if dead.is_empty() && orphans.is_empty() {
        let detail = format!("{all}: none left by a dead node");
        return Check { name: "stale_files".into(), status: Status::Pass, detail, fix: None };
    }
    let mut detail = vec![all];
    let mut fix = Vec::new();
    if !dead.is_empty() {
        detail.push(format!("left by dead nodes: {}", dead.join(", ")));
        fix.push("`hil doctor --clean` removes what dead nodes left, as their domain's next node would");
    }
    if !orphans.is_empty() {
        detail.push(format!("of no node: {}", orphans.join(", ")));
        fix.push("with no bench running, remove those domains' files from /dev/shm by hand");
    }
    Check { name: "stale_files".into(), status: Status::Warn, detail: detail.join("; "), fix: Some(fix.join("; ")) }
}

/// Where iceoryx2 looks for a configuration file (the working directory's, the user's, the
/// machine's).
fn config_files() -> Vec<PathBuf> {
    let mut paths = vec![PathBuf::from("config/iceoryx2.toml")];
    if let Some(home) = std::env::var_os("HOME") {
        paths.push(PathBuf::from(home).join(".config/iceoryx2/iceoryx2.toml"));
    }
    paths.push(PathBuf::from("/etc/iceoryx2/iceoryx2.toml"));
    paths
}

/// The iceoryx2 configuration in force: the bench's processes pin iceoryx2's defaults in code
/// (the domain's file prefix their one change); a file found on the machine is read by a client
/// that loads iceoryx2's own (Python, C), which then may not meet the bench.
pub fn iceoryx2_config() -> Check {
    let pinned = format!(
        "the bench pins iceoryx2's defaults in code, with the file prefix of the domain ({} for {})",
        bridge::service::domain().prefix(),
        bridge::service::domain()
    );
    let found: Vec<String> =
        config_files().into_iter().filter(|p| p.is_file()).map(|p| p.display().to_string()).collect();
    if found.is_empty() {
        let detail = format!("{pinned}; no configuration file on the machine");
        return Check { name: "iceoryx2_config".into(), status: Status::Pass, detail, fix: None };
    }
    Check {
        name: "iceoryx2_config".into(),
        status: Status::Warn,
        detail: format!(
            "{pinned}; but {} is there: a Python or C client that loads iceoryx2's configuration reads it",
            found.join(", ")
        ),
        fix: Some("remove it, or keep its [global] prefix and defaults as iceoryx2 ships them".into()),
    }
}

/// One process's CPU time and the CPU it last ran on, from `/proc/<pid>/stat`.
fn cpu_time(pid: u32) -> Option<(String, u64, usize)> {
    let stat = bridge_runtime::files::read_capped(&PathBuf::from(format!("/proc/{pid}/stat")), 4096).ok()?;
    let (head, rest) = stat.rsplit_once(") ")?;
    let name = head.split_once(" (")?.1.to_string();
    // After the name: state is field 3 of proc(5), so field N is at N - 3.
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (utime, stime): (u64, u64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    Some((name, utime + stime, f.get(36)?.parse().ok()?))
}

/// Every process's CPU time now.
fn all_cpu_times() -> BTreeMap<u32, (String, u64, usize)> {
    let Ok(dir) = std::fs::read_dir("/proc") else { return BTreeMap::new() };
    dir.flatten()
        .take(MAX_PROCS)
        .filter_map(|e| e.file_name().to_str()?.parse::<u32>().ok())
        .filter_map(|pid| Some((pid, cpu_time(pid)?)))
        .collect()
}

/// The CPUs the loop would use (`pinned`, or all the run may use) and the processes busy on
/// them now (at least [`BUSY_SHARE`] of a CPU over a short watch), this one aside.
pub fn loop_cpus(cpus: &[usize], pinned: Option<usize>) -> Check {
    let before = all_cpu_times();
    std::thread::sleep(WATCH);
    let after = all_cpu_times();
    // SAFETY: sysconf takes a name only.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as f64;
    let me = std::process::id();
    let used: Vec<usize> = pinned.map_or_else(|| cpus.to_vec(), |c| vec![c]);
    let mut busy: Vec<(f64, String)> = after
        .iter()
        .filter(|(pid, _)| **pid != me)
        .filter_map(|(pid, (name, t, cpu))| {
            let share = t.saturating_sub(before.get(pid)?.1) as f64 / hz / WATCH.as_secs_f64();
            (share >= BUSY_SHARE && (pinned.is_none() || used.contains(cpu)))
                .then(|| (share, format!("{name} (pid {pid}, {:.0} % of a CPU, on CPU {cpu})", 100.0 * share)))
        })
        .collect();
    busy.sort_by(|a, b| b.0.total_cmp(&a.0));
    let on = match pinned {
        Some(c) => format!("CPU {c} (pinned)"),
        None => format!("CPUs {:?} (hil's affinity, which its processes inherit)", used),
    };
    if busy.is_empty() {
        let detail = format!("the loop would use {on}; nothing else busy on them");
        return Check { name: "loop_cpus".into(), status: Status::Pass, detail, fix: None };
    }
    let names: Vec<String> = busy.into_iter().map(|(_, s)| s).collect();
    Check {
        name: "loop_cpus".into(),
        status: Status::Warn,
        detail: format!("the loop would use {on}; busy on them now: {}", names.join(", ")),
        fix: Some("stop those, or pin the loop away from them (--plant-cpu, --controller-cpu; isolcpus)".into()),
    }
}
