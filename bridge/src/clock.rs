//! The clock every stamp uses: `CLOCK_MONOTONIC` in nanoseconds, and absolute sleeps on it.

/// Now, CLOCK_MONOTONIC, ns.
#[inline]
pub fn now_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    (ts.tv_sec as u64).wrapping_mul(1_000_000_000).wrapping_add(ts.tv_nsec as u64)
}

/// Sleeps until the CLOCK_MONOTONIC time `deadline_ns` (returns at once if it has passed).
/// A signal cuts it short only once SIGINT or SIGTERM has asked the process to stop.
#[inline]
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remainder pointer may be null with TIMER_ABSTIME.
        let rc =
            unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut()) };
        if rc != libc::EINTR || crate::signal::termination_requested() {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_advances_and_sleep_reaches_its_deadline() {
        let a = now_ns();
        sleep_until_ns(a + 2_000_000);
        let b = now_ns();
        assert!(b >= a + 2_000_000);
        // A deadline in the past returns at once (not after `a` ns, were it read as a duration).
        sleep_until_ns(a);
        let c = now_ns();
        assert!(c >= b && c - b < 1_000_000_000, "slept {} ns for a deadline in the past", c - b);
    }
}
