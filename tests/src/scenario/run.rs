//! One scenario run: its spec run as `hil run` runs it, then each expectation measured over
//! its window (the windows placed at the ticks the plant logged its changes at), and evidence
//! written for each check that fails.

use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use bridge_runtime::cli::BadInput;
use bridge_runtime::periods::PeriodRecord;

use super::events::{self, EventTaken};
use super::measure::Evidence;
use super::report::{CheckResult, ScenarioResult};
use super::{Scenario, evidence};
use crate::session::{Launch, RunSummary};
use crate::spec::{Prepared, RunSpec};

impl Scenario {
    /// Runs it in `dir` (namespace `namespace`) and measures its expectations. A bad spec is an
    /// error (bad input); a run that fails gives a result whose `error` says why.
    pub fn run_in(&self, dir: &Path, namespace: &str) -> Result<ScenarioResult> {
        let start = Instant::now();
        let spec = self.spec_in(dir, namespace)?;
        let mut result = ScenarioResult {
            file: self.file.display().to_string(),
            name: self.name.clone(),
            dir: dir.display().to_string(),
            realtime: self.realtime,
            wall_s: 0.0,
            error: None,
            events: Vec::new(),
            checks: Vec::new(),
        };
        let ran = if self.events.is_empty() {
            crate::cmd::run::execute(&spec.checked()?, false)
        } else {
            self.with_events(&spec, &mut result)
        };
        match ran {
            Ok(summary) => match self.verdicts(&summary, dir, &result.events) {
                Ok(checks) => result.checks = checks,
                Err(e) => result.error = Some(format!("{e:#}")),
            },
            Err(e) if e.chain().any(|c| c.is::<BadInput>()) => return Err(e),
            Err(e) => result.error = Some(format!("{e:#}")),
        }
        if result.error.is_some() {
            result.checks = self.expect.iter().map(|e| self.unmeasured(e)).collect();
        }
        result.wall_s = start.elapsed().as_secs_f64();
        Ok(result)
    }

    /// Runs it in a fresh folder under `runs/`.
    pub fn run(&self) -> Result<ScenarioResult> {
        let dir = crate::launch::fresh_run_dir(Path::new("runs"), "test-")?;
        self.run_in(&dir, &format!("hil-test-{}", std::process::id()))
    }

    /// The checks of a run, or why it gave none.
    fn verdicts(&self, summary: &RunSummary, dir: &Path, taken: &[EventTaken]) -> Result<Vec<CheckResult>> {
        if summary.lockstep_identical == Some(false) {
            anyhow::bail!("the lock-step run is not bit-identical to the same code in one process");
        }
        let periods = PeriodRecord::read_csv(&dir.join(PeriodRecord::FILE))?;
        let run = Evidence {
            summary,
            periods: &periods,
            spring_n_per_m: self.params.flex_plate.stiffness_n_per_m,
            rate_hz: self.spec.rate_hz,
        };
        // The windows start where the plant took the changes, not where the file put them.
        let changes = summary.plant.timeline.iter().filter_map(|c| Some((c.name.clone()?, c.at_s)));
        let events: Vec<(String, f64)> =
            changes.chain(taken.iter().filter_map(|e| Some((e.name.clone()?, e.sim_time_s)))).collect();
        let mut checks = Vec::with_capacity(self.expect.len());
        for e in &self.expect {
            let window = self.window(&e.window, &events).map_err(anyhow::Error::msg)?;
            let measured = run.measure(&e.check, window, e.window.given());
            let (bound, relation, unit) = e.check.bound();
            let passed = match (&measured, relation) {
                (Ok(m), super::expect::Relation::AtLeast) => *m >= bound,
                (Ok(m), super::expect::Relation::AtMost) => *m <= bound,
                (Err(_), _) => false,
            };
            let mut c = CheckResult {
                name: e.name.clone(),
                check: e.check.kind().into(),
                from_s: window.0,
                to_s: window.1,
                measured: measured.as_ref().ok().copied(),
                bound,
                relation,
                unit: unit.into(),
                passed,
                note: measured.err(),
                evidence: None,
                recording: None,
            };
            if !passed && !e.check.whole_run_only() {
                c.evidence = Some(evidence::write(dir, &c, &run)?);
                // The recording is a second view of the same periods: its failure is noted, not fatal.
                match evidence::record(dir, &c, run.spring_n_per_m) {
                    Ok(path) => c.recording = Some(path),
                    Err(e) => println!("  (no recording of `{}`'s window: {e:#})", c.name),
                }
            }
            checks.push(c);
        }
        Ok(checks)
    }

    /// Runs `spec` in real time with the scenario's process events applied; its summary is
    /// written as `hil run` writes it.
    fn with_events(&self, spec: &RunSpec, result: &mut ScenarioResult) -> Result<RunSummary> {
        let Prepared { launch, .. } = spec.prepare()?;
        if !self.realtime {
            return self.with_presets(spec, &launch, result);
        }
        let mut running = crate::session::start(&launch)?;
        let mut applied = events::apply(&self.events, &mut running, &launch)?;
        let summary = if applied.replaced { running.finish_replaced()? } else { running.finish()? };
        if let (Some(t0), Some(period)) = (summary.plant.first_tick_ns, summary.plant.period_ns) {
            applied.place(t0, period, &summary.plant.stall_log);
        }
        result.events = applied.taken;
        written(summary, spec, &launch)
    }

    /// A lock-step run whose `set` events are sent for their ticks before its plant starts.
    fn with_presets(&self, spec: &RunSpec, launch: &Launch, result: &mut ScenarioResult) -> Result<RunSummary> {
        let mut presets = None;
        let running = crate::session::start_then(launch, &mut || {
            presets = Some(events::preset(&self.events, launch)?);
            Ok(())
        })?;
        let summary = running.finish()?;
        let period_ns = summary.plant.period_ns.unwrap_or_else(|| (1e9 / self.spec.rate_hz).round() as u64);
        if let Some(p) = presets {
            result.events = events::taken_presets(&self.events, p, period_ns)?;
        }
        written(summary, spec, launch)
    }

    /// An expectation of a run that gave no verdicts.
    fn unmeasured(&self, e: &super::Expect) -> CheckResult {
        let (bound, relation, unit) = e.check.bound();
        CheckResult {
            name: e.name.clone(),
            check: e.check.kind().into(),
            from_s: 0.0,
            to_s: self.spec.duration_s,
            measured: None,
            bound,
            relation,
            unit: unit.into(),
            passed: false,
            note: Some("the run gave no verdict".into()),
            evidence: None,
            recording: None,
        }
    }
}

/// `summary` with the spec it ran, written as `hil run` writes it.
fn written(mut summary: RunSummary, spec: &RunSpec, launch: &Launch) -> Result<RunSummary> {
    summary.spec = Some(spec.clone());
    bridge_runtime::files::write_json(&launch.dir.join(crate::cmd::run::SUMMARY_FILE), &summary.json())?;
    Ok(summary)
}
