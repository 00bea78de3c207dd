//! How a loop waits for its next event: spinning, blocking, or sleeping then spinning.
//!
//! On this kind of machine (2 vCPUs) a blocking wake-up across cores costs 65-80 µs, which is most
//! of a 10 kHz period; busy-polling costs a core but answers in about a microsecond. `hybrid`
//! sleeps (with a 1 ns timer slack) until `margin` before the deadline and spins from there.

use std::fmt;

use crate::clock;

/// The wait strategy of a loop (`--wait spin|block|hybrid` on every command line).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum WaitMode {
    /// Busy-poll: lowest latency, one core per process.
    #[default]
    Spin,
    /// Block on iceoryx2 events and absolute sleeps: no CPU, wake-up latency of the OS.
    Block,
    /// Sleep until shortly before the deadline, then spin.
    Hybrid,
}

impl fmt::Display for WaitMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Spin => "spin",
            Self::Block => "block",
            Self::Hybrid => "hybrid",
        })
    }
}

/// The longest a loop sleeps at once, ns: then it looks at its stop flag and its deadline again,
/// so that a deadline far off (a peer's stamps that jump) never makes it deaf to SIGTERM.
pub const MAX_SLEEP_NS: u64 = 10_000_000;

/// Default spin margin of `hybrid`, ns: the sleep ends this long before the deadline.
pub const DEFAULT_SPIN_MARGIN_NS: u64 = 20_000;

/// Waits that need no transport: idle until a deadline in the chosen mode.
#[derive(Debug, Clone, Copy)]
pub struct Pacer {
    /// The mode.
    pub mode: WaitMode,
    /// `hybrid`'s margin, ns.
    pub margin_ns: u64,
}

impl Pacer {
    /// Idles towards `deadline_ns` without passing it: `spin` returns at once (the caller
    /// polls), `hybrid` sleeps until `margin` before it, `block` sleeps until it; neither for
    /// longer than [`MAX_SLEEP_NS`] at once.
    #[inline]
    pub fn idle_towards(&self, deadline_ns: u64, now_ns: u64) {
        let bounded = |t: u64| t.min(now_ns.saturating_add(MAX_SLEEP_NS));
        match self.mode {
            WaitMode::Spin => {}
            WaitMode::Hybrid => {
                if deadline_ns > now_ns.saturating_add(self.margin_ns) {
                    clock::sleep_until_ns(bounded(deadline_ns - self.margin_ns));
                }
            }
            WaitMode::Block => clock::sleep_until_ns(bounded(deadline_ns)),
        }
    }
}
