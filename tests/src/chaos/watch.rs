//! A subscriber beside viz that checks every sample it sees: the applied torque is finite and
//! within the command limit, and in safe state it is the safe torque (unless the drive limited
//! it).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::{Context, Result};
use bridge::sample::sensor_flags;
use bridge::{Namespace, Observer};

/// What the watcher saw.
#[derive(Debug, Clone, Default)]
pub struct WatchReport {
    /// Samples checked (measurements, not handshakes or end markers).
    pub samples: u64,
    /// Those flagged `SAFE_STATE` after the first.
    pub safe_samples: u64,
    /// Times, after [`Watcher::mark_fault`], a sample out of safe state followed one in it (the
    /// loop resumed after the fault).
    pub resumed_after_fault: u64,
    /// The first few samples that broke a rule, described.
    pub violations: Vec<String>,
    /// Samples that broke a rule.
    pub violation_count: u64,
    /// Whether it failed to watch (the reason).
    pub error: Option<String>,
}

/// The running watcher.
pub struct Watcher {
    stop: Arc<AtomicBool>,
    fault: Arc<AtomicBool>,
    seen: Arc<AtomicU64>,
    thread: JoinHandle<WatchReport>,
}

impl Watcher {
    /// Subscribes now (before the plant starts) and watches in a thread of its own.
    pub fn start(ns: &Namespace, safe_torque_nm: f64, limit_nm: f64) -> Result<Self> {
        let (stop, seen) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicU64::new(0)));
        let fault = Arc::new(AtomicBool::new(false));
        let (flag, count, marked) = (Arc::clone(&stop), Arc::clone(&seen), Arc::clone(&fault));
        let (opened_tx, opened) = std::sync::mpsc::channel();
        let ns = ns.clone();
        // iceoryx2's ports stay in the thread that opens them.
        let thread =
            std::thread::spawn(move || match Observer::open(&ns, "chaos-watch", bridge::service::SENSOR_MAX_BUFFER) {
                Ok(observer) => {
                    let _ = opened_tx.send(Ok(()));
                    watch(&observer, [&flag, &marked], &count, safe_torque_nm, limit_nm)
                }
                Err(e) => {
                    let _ = opened_tx.send(Err(e));
                    WatchReport::default()
                }
            });
        opened.recv().context("the watcher thread ended before subscribing")??;
        Ok(Self { stop, fault, seen, thread })
    }

    /// Marks the instant the round's fault is applied: resumptions count from here.
    pub fn mark_fault(&self) {
        self.fault.store(true, Ordering::Relaxed);
    }

    /// Waits until it has seen a measurement (the plant's run has started): `false` after
    /// `timeout`.
    pub fn wait_for_samples(&self, timeout: Duration) -> bool {
        let since = std::time::Instant::now();
        while self.seen.load(Ordering::Relaxed) == 0 {
            if since.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        true
    }

    /// Stops it; its report.
    pub fn finish(self) -> WatchReport {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap_or_else(|_| WatchReport {
            error: Some("the watcher thread panicked".into()),
            ..WatchReport::default()
        })
    }
}

fn watch(
    observer: &Observer,
    [stop, fault]: [&AtomicBool; 2],
    seen: &AtomicU64,
    safe_torque_nm: f64,
    limit_nm: f64,
) -> WatchReport {
    let mut r = WatchReport::default();
    let limited = sensor_flags::PEAK_LIMIT | sensor_flags::CONTINUOUS_LIMIT;
    let mut was_safe = false;
    loop {
        // The last drain comes after the stop request, so nothing sent before it is missed.
        let stopping = stop.load(Ordering::Relaxed);
        loop {
            let s = match observer.receive_sample() {
                Ok(Some(s)) => s,
                Ok(None) => break,
                Err(e) => {
                    r.error = Some(e.to_string());
                    return r;
                }
            };
            if s.flags & (sensor_flags::HANDSHAKE | sensor_flags::END_OF_RUN) != 0 {
                continue;
            }
            r.samples += 1;
            seen.store(r.samples, Ordering::Relaxed);
            let t = s.applied_torque_nm;
            let safe = s.flags & sensor_flags::SAFE_STATE != 0 && s.seq > 0;
            r.safe_samples += u64::from(safe);
            r.resumed_after_fault += u64::from(was_safe && !safe && fault.load(Ordering::Relaxed));
            was_safe = safe;
            let wrong = if !t.is_finite() || t.abs() > limit_nm {
                Some(format!("sample {}: applied torque {t} N·m", s.seq))
            } else if safe && s.flags & limited == 0 && t != safe_torque_nm {
                Some(format!("sample {}: in safe state with {t} N·m, not {safe_torque_nm}", s.seq))
            } else {
                None
            };
            if let Some(w) = wrong {
                r.violation_count += 1;
                if r.violations.len() < 5 {
                    r.violations.push(w);
                }
            }
        }
        if stopping {
            return r;
        }
        std::thread::sleep(Duration::from_millis(if r.samples == 0 { 2 } else { 20 }));
    }
}
