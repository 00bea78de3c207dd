//! Real-time set-up of a loop process: timer slack, CPU pinning, SCHED_FIFO, memory locking.
//! Each step falls back gracefully: it returns a note to print instead of failing the run.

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
/// note per step that could not be applied, or that was applied, for the run's log.
pub fn apply(options: &RtOptions) -> Vec<String> {
    let mut notes = Vec::new();
    // SAFETY: prctl(PR_SET_TIMERSLACK) takes an integer argument and touches no memory.
    if unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) } != 0 {
        notes.push(format!("timer slack not set: {}", std::io::Error::last_os_error()));
    }
    if let Some(cpu) = options.cpu {
        // SAFETY: `set` is a zeroed cpu_set_t; CPU_SET bounds-checks nothing, so check first.
        let result = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            if cpu >= 8 * std::mem::size_of::<libc::cpu_set_t>() {
                -1
            } else {
                libc::CPU_SET(cpu, &mut set);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
            }
        };
        if result == 0 {
            notes.push(format!("pinned to CPU {cpu}"));
        } else {
            notes.push(format!("not pinned to CPU {cpu}: {}", std::io::Error::last_os_error()));
        }
    }
    if let Some(priority) = options.rt_priority {
        let param = libc::sched_param { sched_priority: priority };
        // SAFETY: `param` is a valid sched_param for the calling process (pid 0).
        if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0 {
            notes.push(format!("SCHED_FIFO priority {priority}"));
        } else {
            notes.push(format!("SCHED_FIFO {priority} not permitted: {}", std::io::Error::last_os_error()));
        }
    }
    if options.lock_memory {
        // SAFETY: mlockall takes flags only.
        if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
            notes.push("memory locked".to_string());
        } else {
            notes.push(format!("memory not locked: {}", std::io::Error::last_os_error()));
        }
    }
    notes
}

/// Moves the process to SCHED_IDLE (it runs when a CPU has nothing else to do, and never preempts
/// the loop's processes); threads created afterwards inherit it. For observers such as viz.
pub fn run_as_idle() -> Result<(), String> {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: a valid sched_param for the calling thread (pid 0); SCHED_IDLE needs no privilege.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) } == 0 {
        Ok(())
    } else {
        Err(format!("SCHED_IDLE not set: {}", std::io::Error::last_os_error()))
    }
}

/// Lowers the process's priority to nice 19 (the least CPU share of normal scheduling; threads
/// created afterwards inherit it). For observers such as viz.
pub fn run_as_nice() -> Result<(), String> {
    // SAFETY: setpriority on the calling process with a valid niceness.
    if unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, 19) } == 0 {
        Ok(())
    } else {
        Err(format!("nice 19 not set: {}", std::io::Error::last_os_error()))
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
/// sooner. Older kernels ignore or refuse it: a note says so.
pub fn request_slice(slice_ns: u64) -> Result<(), String> {
    let attr = SchedAttr {
        size: std::mem::size_of::<SchedAttr>() as u32,
        sched_policy: libc::SCHED_OTHER as u32,
        sched_runtime: slice_ns,
        ..SchedAttr::default()
    };
    // SAFETY: `attr` is a valid, initialised sched_attr of the size it declares; pid 0 is the
    // calling thread; flags 0.
    let rc = unsafe { libc::syscall(libc::SYS_sched_setattr, 0, &attr as *const SchedAttr, 0) };
    if rc == 0 { Ok(()) } else { Err(format!("time slice not set: {}", std::io::Error::last_os_error())) }
}
