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
    /// Whether the bound lies inside the probe's p99.9 band (`probe.p999_band_us`): a second
    /// probe of the same length may judge otherwise.
    #[serde(default)]
    pub near_threshold: bool,
    /// What setting up the probe's thread did (pinning, priority).
    pub notes: Vec<String>,
}

/// The cheap checks every real-time run makes first (`hil run`, `stress`, `test`, `margin
/// --realtime`, `chaos`): other loops alive in the domain, and CPUs against the processes that
/// spin. Each problem is printed on one line; all are returned for the run's summary.
pub fn preflight(namespace: &bridge::Namespace, rate_hz: f64, spinning: usize) -> Vec<Check> {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let domains = bridge_runtime::machine::domains_on_machine();
    let checks = vec![bench::other_loops(&domains, Some(namespace)), checks::cpus(cpus, rate_hz, spinning)];
    // Said once a process: a sweep's trials would repeat the same lines (each summary keeps them).
    static SAID: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    for c in checks.iter().filter(|c| matches!(c.status, Status::Warn | Status::Fail)) {
        let fix = c.fix.as_deref().map(|f| format!(" (fix: {f})")).unwrap_or_default();
        let line =
            format!("preflight: {} {}: {}{fix}; `hil doctor` for details", status_name(c.status), c.name, c.detail);
        let mut said = SAID.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if !said.contains(&line) {
            println!("{line}");
            said.push(line);
        }
    }
    checks
}

/// A verdict on a machine for a rate.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// No check failed and the probe's p99.9 is within the bound.
    pub fit: bool,
    /// The bound lies inside the p99.9's band: a second probe may judge otherwise.
    pub near_threshold: bool,
    /// The verdict in words, with its margin and sample count.
    pub text: String,
}

/// The verdict on `checks` and `probe` for a loop at `rate_hz`: fit where no check fails and
/// the probe's p99.9 stays within [`FIT_SHARE_OF_PERIOD`] of the period; near its threshold
/// where the bound lies inside the p99.9's band.
pub fn verdict(rate_hz: f64, checks: &[Check], probe: &Probe) -> Verdict {
    let period_us = 1e6 / rate_hz;
    let bound_us = FIT_SHARE_OF_PERIOD * period_us;
    let failed: Vec<&str> = checks.iter().filter(|c| c.status == Status::Fail).map(|c| c.name.as_str()).collect();
    let timely = probe.p999_us <= bound_us;
    let (lo, hi) = probe.p999_band_us;
    let near_threshold = lo <= bound_us && bound_us <= hi;
    let (side, margin) = if timely { ("under", bound_us - probe.p999_us) } else { ("over", probe.p999_us - bound_us) };
    let mut timing = format!(
        "wake-up p99.9 {:.1} µs, {margin:.1} µs {side} the {bound_us:.1} µs bound ({:.0} % of the period), over {} periods",
        probe.p999_us,
        100.0 * FIT_SHARE_OF_PERIOD,
        probe.periods
    );
    if near_threshold {
        let _ = write!(
            timing,
            "; near its threshold (the p99.9's band is {lo:.1} to {hi:.1} µs): a longer probe (--duration-s) settles it"
        );
    }
    let fit = failed.is_empty() && timely;
    let text = if fit {
        format!("fit for {rate_hz} Hz: {timing}")
    } else if failed.is_empty() {
        format!("not fit for {rate_hz} Hz: {timing}")
    } else {
        format!("not fit for {rate_hz} Hz: {} failed; {timing}", failed.join(", "))
    };
    Verdict { fit, near_threshold, text }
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

    fn probe(p999_us: f64, band: (f64, f64)) -> Probe {
        Probe {
            p50_us: 1.0,
            p99_us: 2.0,
            p999_us,
            max_us: 9.0,
            p999_band_us: band,
            miss_share: 0.0,
            periods: 10,
            wait: "spin".into(),
        }
    }

    #[test]
    fn the_verdict_wants_no_failed_check_and_a_p999_within_a_quarter_period() {
        let pass = Check { name: "cpus".into(), status: Status::Pass, detail: String::new(), fix: None };
        let v = verdict(10_000.0, std::slice::from_ref(&pass), &probe(24.0, (20.0, 24.5)));
        assert!(v.fit && !v.near_threshold, "{v:?}");
        assert!(v.text.starts_with("fit for 10000 Hz: wake-up p99.9 24.0 µs, 1.0 µs under the 25.0 µs"), "{v:?}");
        assert!(v.text.contains("over 10 periods"), "{v:?}");
        let v = verdict(10_000.0, std::slice::from_ref(&pass), &probe(26.0, (25.5, 27.0)));
        assert!(!v.fit && v.text.contains("p99.9 26.0 µs, 1.0 µs over"), "{v:?}");
        let failed = Check { status: Status::Fail, ..pass };
        let v = verdict(1000.0, &[failed], &probe(1.0, (1.0, 1.0)));
        assert!(!v.fit && v.text.starts_with("not fit for 1000 Hz: cpus failed;"), "{v:?}");
    }

    #[test]
    fn a_bound_inside_the_p999_band_is_near_its_threshold_either_side() {
        let pass = Check { name: "cpus".into(), status: Status::Pass, detail: String::new(), fix: None };
        for p999 in [23.0, 27.0] {
            let v = verdict(10_000.0, std::slice::from_ref(&pass), &probe(p999, (20.0, 30.0)));
            assert!(v.near_threshold && v.text.contains("near its threshold"), "{v:?}");
            assert_eq!(v.fit, p999 < 25.0, "{v:?}");
        }
    }

    #[test]
    fn the_band_holds_two_standard_deviations_of_the_tail_count() {
        let (lo, hi) = probe::p999_band_quantiles(100_000);
        // k = 100 beyond the p99.9, √k = 10: ranks 120 and 80 from the top.
        assert!((lo - 0.9988).abs() < 1e-12 && (hi - 0.9992).abs() < 1e-12, "{lo} {hi}");
        let (_, hi) = probe::p999_band_quantiles(1000);
        assert!((hi - 1.0).abs() < 1e-12, "one sample beyond: the band reaches the maximum");
    }
}
