//! SIGINT and SIGTERM as a flag the loops poll: they stop cleanly and write their summaries.

use std::sync::atomic::{AtomicBool, Ordering};

static TERMINATION: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    TERMINATION.store(true, Ordering::Relaxed);
}

/// Installs the handler for SIGINT and SIGTERM (once per process is enough).
pub fn install_termination_handler() {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// Whether SIGINT or SIGTERM has arrived.
#[inline]
pub fn termination_requested() -> bool {
    TERMINATION.load(Ordering::Relaxed)
}
