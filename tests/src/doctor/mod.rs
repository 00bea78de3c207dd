//! `hil doctor`: is this machine fit for a loop at a rate, and what to change.
//!
//! - [`checks`]: the kernel's and the system's knobs, each judged with its fix.
//! - [`probe`]: the bench's own pacing at the rate, its wake-up latency.
//! - [`cyclictest`]: rt-tests' cyclictest with the same interval, priority and CPU, beside it.
//!
//! - [`bench`]: the bench's own state in every domain: other loops alive, stale files, the
//!   iceoryx2 configuration, the loop's CPUs and what else runs on them.

pub mod bench;
pub mod checks;
pub mod cyclictest;
pub mod probe;

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

pub use checks::{Check, Readings, Status};
pub use probe::Probe;

/// A probe's p99.9 wake-up latency must stay within this share of the period for a verdict of
/// fit (a quarter: the model step and the answer's round trip need the rest).
pub const FIT_SHARE_OF_PERIOD: f64 = 0.25;

/// What `hil doctor` found (`--json`; `hil schema`'s `doctor`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DoctorReport {
    /// The rate judged, Hz.
    pub rate_hz: f64,
    /// The checks, in order.
    pub checks: Vec<Check>,
    /// The bench's pacing at the rate.
    pub probe: Probe,
    /// cyclictest's figures with the probe's interval, priority and CPU, where it is installed
    /// (null where it is not).
    pub cyclictest: Option<Probe>,
    /// `fit for R Hz`, or `not fit for R Hz: ...` with the reasons.
    pub verdict: String,
    /// Whether the verdict is fit.
    pub fit: bool,
    /// What setting up the probe's thread did (pinning, priority).
    pub notes: Vec<String>,
}

/// The cheap checks every real-time run makes first (`hil run`, `stress`, `test`, `margin
/// --realtime`, `chaos`): other loops alive in the domain, and CPUs against the processes that
/// spin. Each problem is printed on one line; all are returned for the run's summary.
pub fn preflight(namespace: &bridge::Namespace, rate_hz: f64, spinning: usize) -> Vec<Check> {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let domains = bridge::service::domains_on_machine();
    let checks = vec![bench::other_loops(&domains, Some(namespace)), checks::cpus(cpus, rate_hz, spinning)];
    // Said once a process: a sweep's trials would repeat the same lines (each summary keeps them).
    static SAID: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    for c in checks.iter().filter(|c| matches!(c.status, Status::Warn | Status::Fail)) {
        let fix = c.fix.as_deref().map(|f| format!(" (fix: {f})")).unwrap_or_default();
        let line = format!("preflight: {} {}: {}{fix}", status_name(c.status), c.name, c.detail);
        let mut said = SAID.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if !said.contains(&line) {
            println!("{line}");
            said.push(line);
        }
    }
    checks
}

/// The verdict on `checks` and `probe` for a loop at `rate_hz`: fit where no check fails and
/// the probe's p99.9 stays within [`FIT_SHARE_OF_PERIOD`] of the period.
pub fn verdict(rate_hz: f64, checks: &[Check], probe: &Probe) -> (bool, String) {
    let period_us = 1e6 / rate_hz;
    let mut reasons: Vec<String> = checks.iter().filter(|c| c.status == Status::Fail).map(|c| c.name.clone()).collect();
    if probe.p999_us > FIT_SHARE_OF_PERIOD * period_us {
        reasons.push(format!(
            "wake-up p99.9 {:.1} µs over {:.0} % of the {period_us:.1} µs period",
            probe.p999_us,
            100.0 * FIT_SHARE_OF_PERIOD
        ));
    }
    if reasons.is_empty() {
        (true, format!("fit for {rate_hz} Hz"))
    } else {
        (false, format!("not fit for {rate_hz} Hz: {}", reasons.join("; ")))
    }
}

impl DoctorReport {
    /// JUnit XML: one testcase per check and one for the probe; a failed check or an unfit
    /// probe is a failure, a skipped check skipped.
    pub fn junit(&self) -> String {
        let esc = crate::scenario::report::esc;
        let mut cases = String::new();
        for c in &self.checks {
            let _ = write!(cases, "    <testcase classname=\"hil doctor\" name=\"{}\">", esc(&c.name));
            let fix = c.fix.as_deref().map(|f| format!("; fix: {f}")).unwrap_or_default();
            match c.status {
                Status::Fail => {
                    let _ =
                        write!(cases, "<failure message=\"{}\" type=\"fail\"/>", esc(&format!("{}{fix}", c.detail)));
                }
                Status::Skip => cases.push_str("<skipped/>"),
                Status::Pass | Status::Warn => {
                    let _ = write!(
                        cases,
                        "<system-out>{}: {}{}</system-out>",
                        status_name(c.status),
                        esc(&c.detail),
                        esc(&fix)
                    );
                }
            }
            cases.push_str("</testcase>\n");
        }
        let p = &self.probe;
        let _ = write!(cases, "    <testcase classname=\"hil doctor\" name=\"verdict\">");
        if !self.fit {
            let _ = write!(cases, "<failure message=\"{}\" type=\"unfit\"/>", esc(&self.verdict));
        }
        let _ = writeln!(
            cases,
            "<system-out>probe ({}): p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs</system-out></testcase>",
            p.wait, p.p50_us, p.p99_us, p.p999_us, p.max_us
        );
        let failures = self.checks.iter().filter(|c| c.status == Status::Fail).count() + usize::from(!self.fit);
        let skipped = self.checks.iter().filter(|c| c.status == Status::Skip).count();
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"hil doctor\">\n  <testsuite name=\"hil doctor {} Hz\" tests=\"{}\" failures=\"{failures}\" skipped=\"{skipped}\">\n{cases}  </testsuite>\n</testsuites>\n",
            self.rate_hz,
            self.checks.len() + 1
        )
    }
}

/// A status as the report prints it.
pub fn status_name(s: Status) -> &'static str {
    match s {
        Status::Pass => "pass",
        Status::Warn => "warn",
        Status::Fail => "fail",
        Status::Skip => "skip",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn probe(p999_us: f64) -> Probe {
        Probe { p50_us: 1.0, p99_us: 2.0, p999_us, max_us: 9.0, miss_share: 0.0, periods: 10, wait: "spin".into() }
    }

    #[test]
    fn the_verdict_wants_no_failed_check_and_a_p999_within_a_quarter_period() {
        let pass = Check { name: "cpus".into(), status: Status::Pass, detail: String::new(), fix: None };
        assert_eq!(verdict(10_000.0, std::slice::from_ref(&pass), &probe(24.0)), (true, "fit for 10000 Hz".into()));
        let (fit, why) = verdict(10_000.0, std::slice::from_ref(&pass), &probe(26.0));
        assert!(!fit && why.contains("p99.9 26.0"), "{why}");
        let failed = Check { status: Status::Fail, ..pass };
        let (fit, why) = verdict(1000.0, &[failed], &probe(1.0));
        assert!(!fit && why.ends_with(": cpus"), "{why}");
    }
}
