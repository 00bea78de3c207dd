//! The watchdog: a thread that reports outages and dead controllers while the loop runs, from
//! the loop's atomic flags and the node registry. Printing and listing nodes are I/O, kept off
//! the loop's thread.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use bridge::Namespace;
use bridge_runtime::registry::{self, PeerState};

/// What the loop tells the watchdog, lock-free.
#[derive(Default)]
pub(super) struct WatchdogFlags {
    pub tick: AtomicU64,
    pub in_outage: AtomicBool,
    pub outage_started_tick: AtomicU64,
    pub done: AtomicBool,
    /// Dead or gone controllers found so far (the loop's recording reads it).
    pub deaths: AtomicU64,
}

/// The running watchdog.
pub(super) struct Watchdog {
    pub flags: Arc<WatchdogFlags>,
    thread: Option<std::thread::JoinHandle<u64>>,
}

impl Watchdog {
    /// Starts it for a loop of period `period_ns`.
    pub fn spawn(ns: Namespace, period_ns: u64, lockstep: bool) -> Self {
        let flags = Arc::new(WatchdogFlags::default());
        let watched = Arc::clone(&flags);
        let thread = std::thread::spawn(move || watch(&ns, &watched, period_ns, lockstep));
        Self { flags, thread: Some(thread) }
    }

    /// Stops it; returns the dead or gone controllers it found, or a note if it failed.
    pub fn finish(&mut self) -> Result<u64, String> {
        self.flags.done.store(true, Ordering::Relaxed);
        let thread = self.thread.take().ok_or_else(|| "the watchdog was stopped twice".to_string())?;
        thread.join().map_err(|_| "the watchdog thread panicked: controller deaths not counted".to_string())
    }
}

fn watch(ns: &Namespace, flags: &WatchdogFlags, period_ns: u64, lockstep: bool) -> u64 {
    let mut deaths = 0;
    let mut reported_outage = false;
    let mut reported_gone = false;
    let mut last_check = Instant::now();
    let at = |t: u64| {
        if lockstep { format!("tick {t}") } else { format!("tick {t} ({:.3} s)", t as f64 * period_ns as f64 * 1e-9) }
    };
    while !flags.done.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(20));
        let in_outage = flags.in_outage.load(Ordering::Relaxed);
        if in_outage && !reported_outage {
            let start = flags.outage_started_tick.load(Ordering::Relaxed);
            println!("plant: controller silent since {}: holding the safe torque", at(start));
            reported_outage = true;
        } else if !in_outage && reported_outage {
            println!("plant: controller answering again at {}", at(flags.tick.load(Ordering::Relaxed)));
            reported_outage = false;
        }
        // While the controller is silent, ask the node registry (every 200 ms) whether its
        // process is gone.
        if in_outage && !reported_gone && last_check.elapsed() >= Duration::from_millis(200) {
            last_check = Instant::now();
            reported_gone = controller_gone(ns);
            deaths += u64::from(reported_gone);
            flags.deaths.store(deaths, Ordering::Relaxed);
        }
        if !in_outage {
            reported_gone = false;
        }
    }
    deaths
}

/// Whether the controller's process is gone: dead (registered, process gone; its resources are
/// then removed) or already cleaned away by a node created since (iceoryx2 removes dead nodes
/// then). Says what it found.
fn controller_gone(ns: &Namespace) -> bool {
    match registry::peer_state(ns, "controller") {
        Ok(PeerState::Alive) => false,
        Ok(PeerState::Dead) => {
            match registry::remove_dead_nodes(ns) {
                Ok(removed) => {
                    let relay = ns.name(bridge::service::RELAY_ROLE);
                    for n in removed {
                        println!("plant: {} (pid {}) is dead; its resources: {}", n.name, n.pid, n.state);
                        if n.name == relay {
                            println!("plant: the relay died: the link to the controller is broken");
                        }
                    }
                }
                Err(e) => println!("plant: the controller is dead; its resources stay: {e}"),
            }
            true
        }
        Ok(PeerState::Absent) => {
            if registry::peer_state(ns, bridge::service::RELAY_ROLE).is_ok_and(|s| s == PeerState::Alive) {
                println!("plant: the remote controller is gone (the relay withdrew its stand-in)");
            } else {
                println!("plant: the controller is gone (no controller node registered)");
            }
            true
        }
        Err(e) => {
            println!("plant: cannot read the node registry: {e}");
            false
        }
    }
}
