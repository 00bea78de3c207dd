//! Real-time set-up of a process: timer slack, CPU pinning, SCHED_FIFO, memory locking, and the
//! lower priorities of observers. Each step falls back gracefully: what could not be applied is
//! a note for the run's log, never a failed run.

use std::io;

/// A set-up step the system refused.
#[derive(Debug, thiserror::Error)]
#[error("{what} not set")]
pub struct RtError {
    /// The step, in words (`SCHED_IDLE`, `nice 19`, ...).
    pub what: &'static str,
    /// The system's answer.
    #[source]
    pub source: io::Error,
}

impl RtError {
    /// The error and its cause in one line, for a run's notes.
    pub fn note(&self) -> String {
        bridge::summary::error_chain(self)
    }
}

/// The one wrapper of a libc call's status: 0 is success, anything else the errno.
fn check(what: &'static str, rc: libc::c_long) -> Result<(), RtError> {
    if rc == 0 { Ok(()) } else { Err(RtError { what, source: io::Error::last_os_error() }) }
}

/// What the user asked for.
#[derive(Debug, Clone, Default)]
pub struct RtOptions {
    /// Pin the process to this CPU.
    pub cpu: Option<usize>,
    /// Run under SCHED_FIFO at this priority (1-99).
    pub rt_priority: Option<i32>,
    /// Lock all current and future memory (no page faults in the loop).
    pub lock_memory: bool,
}

/// Applies the options, always with a timer slack of 1 ns (so sleeps end on time). Returns one
/// note per step that was applied or could not be, for the run's log.
pub fn apply(options: &RtOptions) -> Vec<String> {
    let mut notes = Vec::new();
    // SAFETY: prctl(PR_SET_TIMERSLACK) takes an integer argument and touches no memory.
    let slack = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) };
    if let Err(e) = check("timer slack", slack.into()) {
        notes.push(e.note());
    }
    let mut note = |done: String, result: Result<(), RtError>| notes.push(result.map_or_else(|e| e.note(), |()| done));
    if let Some(cpu) = options.cpu {
        note(format!("pinned to CPU {cpu}"), pin(cpu));
    }
    if let Some(priority) = options.rt_priority {
        let param = libc::sched_param { sched_priority: priority };
        // SAFETY: `param` is a valid sched_param for the calling process (pid 0).
        let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        note(format!("SCHED_FIFO priority {priority}"), check("SCHED_FIFO", rc.into()));
    }
    if options.lock_memory {
        // SAFETY: mlockall takes flags only.
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        note("memory locked".to_string(), check("memory lock", rc.into()));
    }
    notes
}

fn pin(cpu: usize) -> Result<(), RtError> {
    if cpu >= 8 * std::mem::size_of::<libc::cpu_set_t>() {
        return Err(RtError { what: "CPU affinity", source: io::Error::from_raw_os_error(libc::EINVAL) });
    }
    // SAFETY: `set` is a zeroed cpu_set_t and `cpu` is within it (checked above).
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    check("CPU affinity", rc.into())
}

/// Makes the calling thread a helper of the loop's process that keeps off the loop's core: normal
/// scheduling (a thread inherits SCHED_FIFO from the one that made it) and, when the process is
/// pinned to `loop_cpu` (threads inherit the pin), every other online CPU, so that the helper
/// runs beside the loop when a core is free. Returns one note per step.
pub fn helper_thread(loop_cpu: Option<usize>) -> Vec<String> {
    let mut notes = Vec::new();
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: a valid sched_param for the calling thread (pid 0).
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) };
    notes.push(check("SCHED_OTHER", rc.into()).map_or_else(|e| e.note(), |()| "normal scheduling".into()));
    // SAFETY: sysconf takes a name only.
    let online = usize::try_from(unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) }).unwrap_or(1);
    let width = 8 * std::mem::size_of::<libc::cpu_set_t>();
    let Some(cpu) = loop_cpu.filter(|_| online > 1) else { return notes };
    // SAFETY: `set` is a zeroed cpu_set_t and every CPU set is below its width.
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        (0..online.min(width)).filter(|&c| c != cpu).for_each(|c| libc::CPU_SET(c, &mut set));
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    let done = format!("on every CPU but {cpu}");
    notes.push(check("CPU affinity", rc.into()).map_or_else(|e| e.note(), |()| done));
    notes
}

/// The CPU time the calling thread has used, s (`CLOCK_THREAD_CPUTIME_ID`); `None` where the
/// system does not say.
pub fn thread_cpu_s() -> Option<f64> {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime fills the timespec it is given.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    (rc == 0).then_some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

/// The CPUs the calling thread may run on (its affinity mask; children inherit it), in order.
pub fn allowed_cpus() -> Vec<usize> {
    let width = 8 * std::mem::size_of::<libc::cpu_set_t>();
    // SAFETY: `set` is a zeroed cpu_set_t the kernel fills for the calling thread (pid 0).
    let (rc, set) = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        let rc = libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set);
        (rc, set)
    };
    if rc != 0 {
        return Vec::new();
    }
    // SAFETY: CPU_ISSET reads the set within its width.
    (0..width).filter(|&c| unsafe { libc::CPU_ISSET(c, &set) }).collect()
}

/// How an observer (viz) shares the CPU with the loop (`--priority` of viz, `--viz-priority` of hil).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum ObserverPriority {
    /// Normal priority with a 0.1 ms time slice: its wake-ups preempt the loop's busy-polling
    /// within 0.1 ms, near the gap it aims at, and it yields soon.
    #[default]
    Normal,
    /// nice 19: the least CPU share of normal scheduling.
    Nice,
    /// SCHED_IDLE: runs only when a core has nothing else to do; where the loop keeps every core
    /// busy it is starved and loses samples (counted).
    Idle,
}

impl ObserverPriority {
    /// The name the command line uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::Normal => "normal",
            Self::Nice => "nice",
            Self::Idle => "idle",
        }
    }

    /// Applies it to the calling process (threads created afterwards inherit it).
    pub fn apply(self) -> Result<(), RtError> {
        match self {
            Self::Normal => request_slice(100_000),
            Self::Nice => {
                // SAFETY: setpriority on the calling process with a valid niceness.
                check("nice 19", unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, 19) }.into())
            }
            Self::Idle => {
                let param = libc::sched_param { sched_priority: 0 };
                // SAFETY: a valid sched_param for the calling thread (pid 0); SCHED_IDLE needs no privilege.
                check("SCHED_IDLE", unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) }.into())
            }
        }
    }
}

/// The kernel's `struct sched_attr` (SCHED_ATTR_SIZE_VER1), for `sched_setattr(2)`.
#[repr(C)]
#[derive(Default)]
struct SchedAttr {
    size: u32,
    sched_policy: u32,
    sched_flags: u64,
    sched_nice: i32,
    sched_priority: u32,
    sched_runtime: u64,
    sched_deadline: u64,
    sched_period: u64,
    sched_util_min: u32,
    sched_util_max: u32,
}

/// Asks the fair scheduler (EEVDF, Linux 6.12 and later) for a time slice of `slice_ns` for the
/// calling thread (the kernel takes 0.1 to 100 ms; threads created afterwards inherit it). A
/// task with a shorter slice than the running one preempts it sooner after it wakes (within
/// about its own slice: viz waited 67 µs on average here behind a spinning loop) and yields
/// sooner. Older kernels ignore or refuse it: the error says so.
pub fn request_slice(slice_ns: u64) -> Result<(), RtError> {
    let attr = SchedAttr {
        size: std::mem::size_of::<SchedAttr>() as u32,
        sched_policy: libc::SCHED_OTHER as u32,
        sched_runtime: slice_ns,
        ..SchedAttr::default()
    };
    // SAFETY: `attr` is a valid, initialised sched_attr of the size it declares; pid 0 is the
    // calling thread; flags 0.
    let rc = unsafe { libc::syscall(libc::SYS_sched_setattr, 0, &attr as *const SchedAttr, 0) };
    check("time slice", rc)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_helper_thread_of_a_pinned_process_runs_on_the_other_cpus() {
        let affinity = std::thread::spawn(|| {
            let notes = super::helper_thread(Some(0));
            (notes, super::allowed_cpus())
        })
        .join();
        let Ok((notes, on)) = affinity else { panic!("the thread panicked") };
        assert_eq!(notes[0], "normal scheduling");
        // SAFETY: sysconf takes a name only.
        if unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) } > 1 {
            assert!(!on.contains(&0) && !on.is_empty(), "{on:?} {notes:?}");
        }
    }
}
