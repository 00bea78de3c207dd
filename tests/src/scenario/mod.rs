//! `hil test`'s scenarios: a run spec, a timeline of the excitation, injected faults and
//! expectations, in one TOML file; run (lock-step and seeded by default, so a verdict is
//! reproducible) and each expectation measured against its bound.
//!
//! - [`expect`]: the `[[expect]]` checks and their windows.
//! - [`measure`]: what a check measures from the run's summary and period log.
//! - [`events`]: a real-time scenario's process events (kill, restart, stop, set).
//! - [`report`]: the verdicts, printed, as JSON and as JUnit XML.

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow};
use bridge_runtime::cli::bad_input;
use plant::timeline::{Change, TimelineFile};
use serde::Deserialize;

use crate::spec::{RunSpec, VizSink};

pub mod events;
mod evidence;
pub mod expect;
pub mod measure;
pub mod report;
mod run;

pub use events::{Event, EventTaken};
pub use expect::{Check, Expect, WindowSpec};
pub use report::{CheckResult, ScenarioResult, TestReport};

/// The largest scenario file read, bytes.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;
/// Most expectations a scenario holds.
pub const MAX_EXPECTATIONS: usize = 256;

/// A scenario file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: Option<String>,
    description: Option<String>,
    #[serde(default)]
    realtime: bool,
    #[serde(default)]
    run: toml::Table,
    #[serde(default)]
    change: Vec<Change>,
    #[serde(default)]
    event: Vec<Event>,
    faults: Option<toml::Table>,
    #[serde(default)]
    expect: Vec<toml::Table>,
}

/// A scenario, read and checked: what runs, and what is expected of it.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file it came from.
    pub file: PathBuf,
    /// Its name (the file's `name`, else the file's stem).
    pub name: String,
    /// What it is for.
    pub description: Option<String>,
    /// Whether it runs in real time (at the tick rate) rather than lock-step.
    pub realtime: bool,
    /// The run, as `hil run --spec` would run it (its folder, namespace, timeline and faults
    /// are set when it runs).
    pub spec: RunSpec,
    /// The excitation's changes (`[[change]]`, as `plant run --timeline` reads them).
    pub timeline: Vec<Change>,
    /// The process events (`[[event]]`, real time only).
    pub events: Vec<Event>,
    /// The injected faults (`[faults]`, as `--faults F` reads them).
    pub faults: Option<plant::faults::FaultFile>,
    /// The expectations, in the file's order.
    pub expect: Vec<Expect>,
    /// The plant's parameters (the flex plate's stiffness is the reductions' reference).
    pub params: plant::Params,
    /// Whether its run is recorded (`recording.mcap` in its folder).
    pub record: bool,
}

/// How `hil test` runs every scenario, over what the files say.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// Run lock-step scenarios in real time too.
    pub realtime: bool,
    /// Put this controller under every scenario.
    pub under_test: crate::spec::UnderTest,
    /// Record each run (`recording.mcap` in its folder).
    pub record: bool,
}

impl Scenario {
    /// Reads and checks a scenario file, as the files say (no overrides).
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_with(path, &Overrides::default())
    }

    /// Reads and checks a scenario file: every key, value, window and reference is checked
    /// here, before anything runs (bad input, exit 2, one line naming the file and the key).
    pub fn load_with(path: &Path, o: &Overrides) -> Result<Self> {
        let origin = path.display().to_string();
        let text = bridge_runtime::files::read_capped(path, MAX_SCENARIO_BYTES).map_err(bad_input)?;
        let file: ScenarioFile = plant::config_file::parse(&text, &origin).map_err(bad_input)?;
        let refuse = |what: String| bad_input(anyhow!("{origin}: {what}"));
        for key in ["lockstep", "timeline", "out", "json", "namespace", "record"] {
            if file.run.contains_key(key) {
                return Err(refuse(format!("`run.{key}` is set by hil test ({})", instead(key))));
            }
        }
        let realtime = file.realtime || o.realtime;
        let mut base = RunSpec::defaults()?;
        (base.viz, base.lockstep) = (VizSink::None, !realtime);
        let mut spec = crate::spec::over(&base, file.run, &[], &format!("{origin}: [run]"))?.into_inner();
        spec.lockstep = !realtime;
        spec.under_test = o.under_test.over(&spec.under_test);
        let params = match &spec.config {
            Some(p) => plant::Params::load(p).map_err(bad_input)?,
            None => plant::Params::table3(),
        };
        let (freq_hz, amplitude_m) = (spec.excitation.freq_hz, spec.excitation.amplitude_mm * 1e-3);
        let segments = plant::timeline::build(freq_hz, amplitude_m, &file.change, 1.0 / spec.rate_hz)
            .map_err(|e| refuse(e.to_string()))?;
        let faults = file.faults.map(|t| faults(t, path)).transpose().map_err(|e| refuse(format!("[faults]: {e}")))?;
        let name = match file.name {
            Some(n) if (1..=200).contains(&n.len()) => n,
            Some(_) => return Err(refuse("`name` must be 1 to 200 characters".into())),
            None => path.file_stem().map_or_else(|| origin.clone(), |s| s.to_string_lossy().into_owned()),
        };
        let mut s = Scenario {
            file: path.to_path_buf(),
            name,
            description: file.description,
            realtime,
            spec,
            timeline: file.change,
            events: file.event,
            faults,
            expect: Vec::new(),
            params,
            record: o.record,
        };
        if file.expect.len() > MAX_EXPECTATIONS {
            return Err(refuse(format!("at most {MAX_EXPECTATIONS} expectations, got {}", file.expect.len())));
        }
        s.check_events().map_err(refuse)?;
        let events = s.planned_events(&segments);
        for (i, table) in file.expect.into_iter().enumerate() {
            let e = Expect::from_table(table).map_err(|e| refuse(format!("expect {}: {e}", i + 1)))?;
            s.check_expectation(&e, &events).map_err(|m| refuse(format!("expect {} (`{}`): {m}", i + 1, e.name)))?;
            s.expect.push(e);
        }
        Ok(s)
    }

    /// The named changes and events and the times they start at (the changes' on the tick grid).
    fn planned_events(&self, segments: &[plant::timeline::Segment]) -> Vec<(String, f64)> {
        let starts = segments.iter().skip(1).map(|s| s.start_s);
        let changes = self.timeline.iter().zip(starts).filter_map(|(c, at)| Some((c.name.clone()?, at)));
        changes.chain(self.events.iter().filter_map(|e| Some((e.name.clone()?, e.at_s)))).collect()
    }

    fn check_events(&self) -> Result<(), String> {
        if self.events.is_empty() {
            return Ok(());
        }
        if !self.realtime && self.events.iter().any(|e| e.action != events::Action::Set) {
            return Err(
                "process events (`[[event]]`) run in real time: set `realtime = true` (only `set` runs in lock-step)"
                    .into(),
            );
        }
        let plant_set = |e: &events::Event| e.action == events::Action::Set && e.target == events::Target::Plant;
        if !self.realtime && self.events.iter().any(plant_set) {
            return Err("a `set` of the plant's parameters runs in real time (`realtime = true`); in lock-step, \
                 the excitation changes with `[[change]]`"
                .into());
        }
        if self.events.len() > events::MAX_EVENTS {
            return Err(format!("at most {} events, got {}", events::MAX_EVENTS, self.events.len()));
        }
        for (i, e) in self.events.iter().enumerate() {
            let before = i.checked_sub(1).map(|j| &self.events[j]);
            e.check(self.spec.duration_s, before).map_err(|m| format!("event {}: {m}", i + 1))?;
        }
        let names = self
            .timeline
            .iter()
            .filter_map(|c| c.name.as_ref())
            .chain(self.events.iter().filter_map(|e| e.name.as_ref()));
        let mut seen = std::collections::BTreeSet::new();
        for n in names {
            if !seen.insert(n) {
                return Err(format!("two changes or events are named `{n}`"));
            }
        }
        Ok(())
    }

    fn check_expectation(&self, e: &Expect, events: &[(String, f64)]) -> Result<(), String> {
        if self.expect.iter().any(|x| x.name == e.name) {
            return Err("a second expectation of this name".into());
        }
        if e.check.whole_run_only() && e.window.given() {
            return Err(format!("`{}` measures the whole run: it takes no window", e.check.kind()));
        }
        if matches!(e.check, Check::RoundTripUs { .. }) && !self.realtime {
            return Err(
                "`round_trip_us` measures real time: run the scenario with `realtime = true` or `hil test --realtime`"
                    .into(),
            );
        }
        self.window(&e.window, events).map(|_| ())
    }

    /// A window's span, s: `events` give the named changes' times.
    pub fn window(&self, w: &WindowSpec, events: &[(String, f64)]) -> Result<(f64, f64), String> {
        let end = self.spec.duration_s;
        let (from, to) = match (&w.after, w.from_s, w.within_s) {
            (Some(_), Some(_), _) => return Err("give `after` or `from_s`, not both".into()),
            (None, _, Some(_)) => return Err("`within_s` needs `after`".into()),
            (Some(name), None, within) => {
                let Some((_, at)) = events.iter().find(|(n, _)| n == name) else {
                    return Err(format!("`after`: no timeline change is named `{name}`"));
                };
                (*at, within.map_or(w.to_s.unwrap_or(end), |d| at + d))
            }
            (None, from, None) => (from.unwrap_or(self.spec.settle_s.min(end)), w.to_s.unwrap_or(end)),
        };
        if !(from.is_finite() && to.is_finite() && from >= 0.0) {
            return Err(format!("the window {from} s to {to} s is not a span of the run"));
        }
        if to > end + 1e-9 {
            return Err(format!("the window ends at {to} s, past the run's end ({end} s)"));
        }
        if to <= from {
            return Err(format!("the window {from} s to {to} s is empty"));
        }
        Ok((from, to))
    }

    /// The spec of its run in `dir` (namespace `namespace`), its timeline and faults written
    /// there as the files the plant reads.
    pub fn spec_in(&self, dir: &Path, namespace: &str) -> Result<RunSpec> {
        std::fs::create_dir_all(dir).map_err(|e| anyhow!("creating {}: {e}", dir.display()))?;
        let mut spec = self.spec.clone();
        (spec.out, spec.json) = (Some(dir.to_path_buf()), None);
        spec.record = self.record.then(|| dir.join(RECORDING));
        spec.namespace = Some(bridge::Namespace::new(namespace)?);
        if !self.timeline.is_empty() {
            let path = dir.join("timeline.toml");
            bridge_runtime::files::write_atomic(
                &path,
                toml::to_string(&TimelineFile { change: self.timeline.clone() })?.as_bytes(),
            )?;
            spec.excitation.timeline = Some(path);
        }
        if let Some(f) = &self.faults {
            let path = dir.join("faults.toml");
            bridge_runtime::files::write_atomic(&path, f.to_toml().as_bytes())?;
            spec.faults.faults = Some(path);
        }
        Ok(spec)
    }
}

/// A recorded scenario's recording, in its run folder.
pub const RECORDING: &str = "recording.mcap";

/// What to use instead of a `[run]` key `hil test` sets.
fn instead(key: &str) -> &'static str {
    match key {
        "lockstep" => "lock-step unless `realtime = true`",
        "timeline" => "give the changes as `[[change]]` tables",
        "record" => "hil test --record records each scenario",
        _ => "per scenario, under hil test's --out",
    }
}

/// The `[faults]` table, checked as a fault file is; a jitter histogram it names is
/// found beside the scenario file.
fn faults(table: toml::Table, scenario_file: &Path) -> Result<plant::faults::FaultFile> {
    let text = toml::to_string(&table)?;
    let mut s = plant::faults::FaultFile::from_toml(&text, "[faults]")?;
    if let Some(c) = &mut s.command
        && let Some(hgrm) = &c.jitter_hgrm
        && hgrm.is_relative()
    {
        let beside = scenario_file.parent().unwrap_or(Path::new(".")).join(hgrm);
        c.jitter_hgrm = Some(std::path::absolute(&beside).unwrap_or(beside));
    }
    Ok(s)
}
