//! The verdicts: each check's measured value against its bound, a scenario's checks, a whole
//! `hil test`'s scenarios; printed one line a check, as JSON (`--json`) and as JUnit XML
//! (`--junit`: a testsuite per scenario file, a testcase per expectation).

use std::fmt::Write as _;

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use super::expect::Relation;

/// One expectation's verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CheckResult {
    /// The expectation's name.
    pub name: String,
    /// The check (`converge_s`, `force_rms_reduction`, ...).
    pub check: String,
    /// The window it measured, s of simulated time.
    pub from_s: f64,
    /// Its end, s.
    pub to_s: f64,
    /// What it measured (none when it could not: see `note`).
    pub measured: Option<f64>,
    /// The bound.
    pub bound: f64,
    /// Whether the bound is a floor or a ceiling.
    pub relation: Relation,
    /// The unit of `measured` and `bound` (empty for a count or a fraction, `x` for a ratio).
    pub unit: String,
    /// The verdict.
    pub passed: bool,
    /// Why nothing was measured, when nothing was.
    pub note: Option<String>,
    /// A failing check's evidence: a plot of the window's periods (an SVG in the run folder).
    pub evidence: Option<String>,
    /// The same periods as a Rerun recording (`.rrd`), when viz could write it.
    #[serde(default)]
    pub recording: Option<String>,
}

impl CheckResult {
    /// `measured ≥ bound` (or `≤`), one line.
    pub fn describe(&self) -> String {
        // A yes-or-no check is said in words, not as the figure 1 ≥ 1.
        if self.check == super::expect::ACCOUNTED && self.measured.is_some() {
            let how =
                if self.passed { "every sample and command" } else { "NOT every sample and command (see the summary)" };
            return format!("{}: {how} accounted for", self.check);
        }
        let unit = if self.unit.is_empty() { String::new() } else { format!(" {}", self.unit) };
        let op = match (self.relation, self.passed) {
            (Relation::AtLeast, true) => "≥",
            (Relation::AtLeast, false) => "<",
            (Relation::AtMost, true) => "≤",
            (Relation::AtMost, false) => ">",
        };
        match (self.measured, &self.note) {
            (Some(m), _) => format!("{} {}{unit} {op} {}{unit}", self.check, fmt_num(m), fmt_num(self.bound)),
            (None, Some(n)) => format!("{}: {n}", self.check),
            (None, None) => self.check.clone(),
        }
    }
}

/// A number as the report prints it: 4 significant digits.
fn fmt_num(v: f64) -> String {
    if !v.is_finite() || (v.fract() == 0.0 && v.abs() < 1e15) {
        return v.to_string();
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    format!("{v:.digits$}")
}

/// One scenario's run and verdicts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ScenarioResult {
    /// The scenario file.
    pub file: String,
    /// Its name.
    pub name: String,
    /// The run folder.
    pub dir: String,
    /// Whether it ran in real time (else lock-step).
    pub realtime: bool,
    /// Wall time of its run and checks, s.
    pub wall_s: f64,
    /// Why the run gave no verdicts (it failed, or its lock-step channels were not those of the
    /// same code in one process): every check then counts as an error.
    pub error: Option<String>,
    /// The process events, as applied.
    #[serde(default)]
    pub events: Vec<super::EventTaken>,
    /// The checks, in the file's order.
    pub checks: Vec<CheckResult>,
}

impl ScenarioResult {
    /// Whether it ran and every check passed.
    pub fn passed(&self) -> bool {
        self.error.is_none() && self.checks.iter().all(|c| c.passed)
    }

    /// `Ok` when it passed; else an error listing what failed (for `cargo test`).
    pub fn assert_passed(&self) -> Result<()> {
        if let Some(e) = &self.error {
            bail!("scenario `{}`: {e} (run folder {})", self.name, self.dir);
        }
        let failed: Vec<String> =
            self.checks.iter().filter(|c| !c.passed).map(|c| format!("{}: {}", c.name, c.describe())).collect();
        if !failed.is_empty() {
            bail!("scenario `{}` failed {}: {} (run folder {})", self.name, failed.len(), failed.join("; "), self.dir);
        }
        Ok(())
    }
}

/// A `hil test`: its scenarios and the counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TestReport {
    /// The scenarios run, in order.
    pub scenarios: Vec<ScenarioResult>,
    /// Checks run.
    pub checks: usize,
    /// Checks that failed.
    pub failed: usize,
    /// Scenarios whose run gave no verdicts.
    pub errors: usize,
    /// Wall time, s.
    pub wall_s: f64,
}

impl TestReport {
    /// The report of `scenarios`.
    pub fn new(scenarios: Vec<ScenarioResult>, wall_s: f64) -> Self {
        let checks = scenarios.iter().map(|s| s.checks.len()).sum();
        let failed =
            scenarios.iter().filter(|s| s.error.is_none()).flat_map(|s| &s.checks).filter(|c| !c.passed).count();
        let errors = scenarios.iter().filter(|s| s.error.is_some()).count();
        Self { scenarios, checks, failed, errors, wall_s }
    }

    /// Whether every scenario ran and passed.
    pub fn passed(&self) -> bool {
        self.scenarios.iter().all(ScenarioResult::passed)
    }

    /// The JUnit XML: a testsuite per scenario file, a testcase per expectation (its `time` the
    /// run's wall time shared among its checks, so that a suite's cases add up to its run).
    pub fn junit(&self) -> String {
        let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            x,
            "<testsuites name=\"hil test\" tests=\"{}\" failures=\"{}\" errors=\"{}\" time=\"{:.3}\">",
            self.checks,
            self.failed,
            self.scenarios.iter().filter(|s| s.error.is_some()).map(|s| s.checks.len()).sum::<usize>(),
            self.wall_s
        );
        for s in &self.scenarios {
            suite(&mut x, s);
        }
        x.push_str("</testsuites>\n");
        x
    }
}

fn suite(x: &mut String, s: &ScenarioResult) {
    let failures = if s.error.is_some() { 0 } else { s.checks.iter().filter(|c| !c.passed).count() };
    let errors = if s.error.is_some() { s.checks.len() } else { 0 };
    let _ = writeln!(
        x,
        "  <testsuite name=\"{}\" file=\"{}\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{:.3}\">",
        esc(&s.name),
        esc(&s.file),
        s.checks.len(),
        s.wall_s
    );
    let share = s.wall_s / s.checks.len().max(1) as f64;
    for c in &s.checks {
        let _ = writeln!(
            x,
            "    <testcase classname=\"{}\" name=\"{}\" file=\"{}\" time=\"{share:.3}\">",
            esc(&s.name),
            esc(&c.name),
            esc(&s.file)
        );
        if let Some(e) = &s.error {
            let _ = writeln!(x, "      <error message=\"{}\" type=\"run\"/>", esc(e));
        } else if !c.passed {
            let evidence = [("evidence", &c.evidence), ("recording", &c.recording)]
                .iter()
                .filter_map(|(k, v)| v.as_deref().map(|v| format!("\n{k}: {v}")))
                .collect::<String>();
            let _ = writeln!(
                x,
                "      <failure message=\"{}\" type=\"{}\">{}{}</failure>",
                esc(&c.describe()),
                esc(&c.check),
                esc(&format!("window {} s to {} s", c.from_s, c.to_s)),
                esc(&evidence)
            );
        }
        let _ = writeln!(x, "      <system-out>run folder: {}</system-out>", esc(&s.dir));
        x.push_str("    </testcase>\n");
    }
    x.push_str("  </testsuite>\n");
}

/// Text escaped for XML attributes and content (the JUnit report's, the evidence's SVG).
pub(crate) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && !matches!(c, '\n' | '\t' | '\r') => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// Prints a scenario's verdicts, one line a check.
pub fn print(s: &ScenarioResult) {
    println!("{} ({}, {:.1} s{})", s.name, s.file, s.wall_s, if s.realtime { ", real time" } else { "" });
    if let Some(e) = &s.error {
        println!("  ERROR  {e}");
    }
    for c in &s.checks {
        let verdict = if s.error.is_some() {
            "ERROR"
        } else if c.passed {
            "pass "
        } else {
            "FAIL "
        };
        let evidence = [&c.evidence, &c.recording].iter().filter_map(|v| v.as_deref()).collect::<Vec<_>>();
        let evidence = if evidence.is_empty() { String::new() } else { format!("  [{}]", evidence.join(", ")) };
        println!("  {verdict}  {}: {}{evidence}", c.name, c.describe());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(name: &str, measured: Option<f64>, passed: bool) -> CheckResult {
        CheckResult {
            name: name.into(),
            check: "converge_s".into(),
            from_s: 1.0,
            to_s: 3.0,
            measured,
            bound: 2.0,
            relation: Relation::AtMost,
            unit: "s".into(),
            passed,
            note: measured.is_none().then(|| "not converged".into()),
            evidence: (!passed).then(|| "runs/x/evidence/a.svg".into()),
            recording: None,
        }
    }

    #[test]
    fn the_junit_report_has_a_suite_a_scenario_and_a_case_a_check_with_its_failure() {
        let s = ScenarioResult {
            file: "tests/scenarios/step.toml".into(),
            name: "step <20 & 18>".into(),
            dir: "runs/x".into(),
            realtime: false,
            wall_s: 2.0,
            error: None,
            events: Vec::new(),
            checks: vec![check("settles", Some(0.5), true), check("holds", None, false)],
        };
        let r = TestReport::new(vec![s], 2.5);
        assert_eq!((r.checks, r.failed, r.errors, r.passed()), (2, 1, 0, false));
        let x = r.junit();
        assert!(x.contains("<testsuite name=\"step &lt;20 &amp; 18&gt;\" file=\"tests/scenarios/step.toml\" tests=\"2\" failures=\"1\""), "{x}");
        assert_eq!(x.matches("<testcase ").count(), 2, "{x}");
        assert!(x.contains("<failure message=\"converge_s: not converged\""), "{x}");
        assert!(x.contains("evidence: runs/x/evidence/a.svg</failure>"), "{x}");
        assert_eq!(check("a", Some(2.5), false).describe(), "converge_s 2.500 s > 2 s");
        let accounted = CheckResult {
            check: "accounted".into(),
            measured: Some(1.0),
            bound: 1.0,
            passed: true,
            ..check("b", None, true)
        };
        assert_eq!(accounted.describe(), "accounted: every sample and command accounted for");
    }
}
