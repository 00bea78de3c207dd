//! `hil test`: scenario files found, all read and checked before any runs, each run in its own
//! folder, the verdicts printed and written (JSON, JUnit XML).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Result, anyhow, bail};
use bridge_runtime::cli::bad_input;

use super::ReportFiles;
use crate::scenario::{Overrides, Scenario, TestReport, report};

/// `hil test`.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct TestArgs {
    /// Scenario files, or folders of them (their `*.toml`, sorted).
    #[arg(required = true, value_name = "PATH")]
    pub paths: Vec<PathBuf>,
    /// Run only the scenarios whose name or file holds this text (case-insensitive).
    #[arg(short = 'k', value_name = "PATTERN")]
    pub pattern: Option<String>,
    /// Put this controller under every scenario (as `hil run --controller-cmd` or
    /// `--controller-fmu`), in place of the one a scenario names.
    #[command(flatten)]
    pub under_test: crate::spec::UnderTest,
    /// Run lock-step scenarios in real time, at their tick rate.
    #[arg(long)]
    pub realtime: bool,
    /// Record each scenario's run at full rate: `recording.mcap` in its folder (as `hil run
    /// --record`).
    #[arg(long)]
    pub record: bool,
    /// Folder of the runs, one per scenario (default runs/test-<UTC time>); the report is
    /// `report.json` in it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub report: ReportFiles,
}

/// Most scenario files one `hil test` runs.
pub const MAX_SCENARIOS: usize = 1000;

/// Runs the scenarios; exit 1 when a check fails or a run gives no verdict, 2 on a bad one.
pub fn main(a: &TestArgs) -> Result<()> {
    let start = Instant::now();
    let o = Overrides { realtime: a.realtime, under_test: a.under_test.clone(), record: a.record };
    let mut scenarios = Vec::new();
    for file in files(&a.paths)? {
        let s = Scenario::load_with(&file, &o)?;
        let pattern = a.pattern.as_deref().map(str::to_lowercase);
        let text = format!("{} {}", s.name, file.display()).to_lowercase();
        if pattern.is_none_or(|p| text.contains(&p)) {
            scenarios.push(s);
        }
    }
    if scenarios.is_empty() {
        return Err(bad_input(anyhow!("no scenario matches -k {}", a.pattern.as_deref().unwrap_or(""))));
    }
    bridge_runtime::files::check_writable(a.out.as_deref(), &a.report.paths()).map_err(bad_input)?;
    let out = match &a.out {
        Some(d) => d.clone(),
        None => crate::launch::fresh_run_dir(Path::new("runs"), "test-")?,
    };
    bridge::signal::install_termination_handler();
    let mut results = Vec::with_capacity(scenarios.len());
    for (i, s) in scenarios.iter().enumerate() {
        let stem = s.file.file_stem().map_or_else(|| format!("scenario-{i}"), |n| n.to_string_lossy().into_owned());
        let r = s.run_in(&out.join(format!("{:02}-{stem}", i + 1)), &format!("hil-test-{}-{i}", std::process::id()))?;
        report::print(&r);
        results.push(r);
        if bridge::signal::termination_requested() {
            break;
        }
    }
    let r = TestReport::new(results, start.elapsed().as_secs_f64());
    let path = out.join("report.json");
    bridge_runtime::files::write_json(&path, &r)?;
    a.report.write(&r, || r.junit())?;
    println!(
        "hil test: {} scenarios, {} checks: {} passed, {} failed, {} scenarios without verdict ({:.1} s); report {}",
        r.scenarios.len(),
        r.checks,
        r.checks - r.failed - r.scenarios.iter().filter(|s| s.error.is_some()).map(|s| s.checks.len()).sum::<usize>(),
        r.failed,
        r.errors,
        r.wall_s,
        path.display()
    );
    if !r.passed() {
        bail!("{} of {} checks failed, {} scenarios gave no verdict", r.failed, r.checks, r.errors);
    }
    Ok(())
}

/// The scenario files of `paths`: files as given, folders' `*.toml` sorted.
fn files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let entries = std::fs::read_dir(p).map_err(|e| bad_input(anyhow!("{}: {e}", p.display())))?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && f.extension().is_some_and(|x| x == "toml"))
                .collect();
            found.sort();
            out.extend(found);
        } else if p.is_file() {
            out.push(p.clone());
        } else {
            return Err(bad_input(anyhow!("{}: no such scenario file or folder", p.display())));
        }
        if out.len() > MAX_SCENARIOS {
            return Err(bad_input(anyhow!("more than {MAX_SCENARIOS} scenario files")));
        }
    }
    Ok(out)
}
