//! `hil replay F.mcap`: a recording played back, open loop against the controller under test or
//! resimulated from its spec; a report (`--json`, `--junit`) and exit 0 when the streams agree,
//! 1 when they diverge.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Result, anyhow, bail};
use bridge_runtime::cli::{bad_input, non_negative};
use clap::ValueEnum;
use serde::{Deserialize, Serialize};

use super::ReportFiles;
use crate::recording::Recording;
use crate::replay::{self, OpenLoopReport, ResimReport};
use crate::scenario::expect::Relation;
use crate::scenario::{CheckResult, ScenarioResult, TestReport};
use crate::spec::{CheckedSpec, RunSpec, VizSink};

/// How `hil replay` plays a recording back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReplayMode {
    /// The recorded samples fed, in lock-step, to the controller under test; its commands
    /// compared with the recorded ones.
    OpenLoop,
    /// The recorded lock-step run re-run from its spec; the streams compared, hashed.
    Resim,
}

/// `hil replay`.
#[derive(clap::Args)]
pub struct ReplayArgs {
    /// The recording (`hil run --record`, or `plant run --record`: open loop only).
    #[arg(value_name = "FILE.mcap")]
    pub recording: PathBuf,
    /// open-loop or resim.
    #[arg(long, value_enum, default_value_t = ReplayMode::OpenLoop)]
    pub mode: ReplayMode,
    /// open-loop: our controller with the recorded spec's flags (its defaults for a `plant run`
    /// recording), these of its flags over them
    /// (`"--gain 0.5 --identification 0"`: the controller's mode flags, as `hil run` takes them),
    /// whichever controller the recording had.
    #[arg(long, value_name = "FLAGS", allow_hyphen_values = true, conflicts_with_all = ["controller_cmd", "controller_fmu"])]
    pub controller_flags: Option<String>,
    /// open-loop: this controller instead (as `hil run --controller-cmd` or
    /// `--controller-fmu`).
    #[command(flatten)]
    pub under_test: crate::spec::UnderTest,
    /// open-loop: how far a torque may differ from the recorded one, N·m (0: bit for bit).
    #[arg(long, default_value_t = 0.0, value_parser = non_negative)]
    pub tolerance_nm: f64,
    /// open-loop: how long one answer may take, s.
    #[arg(long, default_value_t = 2.0, value_parser = bridge_runtime::cli::duration_s)]
    pub timeout_s: f64,
    /// The replay's folder (default runs/replay-<UTC time>); the report is `replay.json` in it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub report: ReportFiles,
}

/// What `hil replay` found (`--json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ReplayReport {
    /// The recording.
    pub recording: String,
    /// `open-loop` or `resim`.
    pub mode: String,
    /// Whether the streams agree.
    pub passed: bool,
    /// The open-loop comparison.
    pub open_loop: Option<OpenLoopReport>,
    /// The resimulation's.
    pub resim: Option<ResimReport>,
}

/// Replays.
pub fn main(a: &ReplayArgs) -> Result<()> {
    let start = Instant::now();
    let rec = Recording::read(&a.recording).map_err(bad_input)?;
    let spec = recorded_spec(&rec, a.mode)?;
    crate::launch::in_run_dir(a.out.as_deref(), "replay-", |out| replay_in(a, &rec, spec, out, start))
}

/// The replay, its files in `out`.
fn replay_in(a: &ReplayArgs, rec: &Recording, spec: RunSpec, out: PathBuf, start: Instant) -> Result<()> {
    std::fs::create_dir_all(&out).map_err(|e| anyhow!("creating {}: {e}", out.display()))?;
    let mut spec = RunSpec { out: Some(out.clone()), json: None, viz: VizSink::None, record: None, ..spec };
    restore_files(rec, &mut spec, &out).map_err(bad_input)?;
    spec.namespace = Some(bridge::Namespace::new(&format!("hil-replay-{}", std::process::id()))?);
    let report = match a.mode {
        ReplayMode::OpenLoop => open_loop(a, rec, spec)?,
        ReplayMode::Resim => resim(a, rec, spec, &out)?,
    };
    bridge_runtime::files::write_json(&out.join("replay.json"), &report)?;
    a.report.write(&report, || {
        let wall_s = start.elapsed().as_secs_f64();
        TestReport::new(vec![as_scenario(&report, &out, wall_s)], wall_s).junit()
    })?;
    if !report.passed {
        bail!("the replayed streams diverge from the recording's; see {}", out.join("replay.json").display());
    }
    Ok(())
}

/// The open-loop replay against the recording's controller, ours with `--controller-flags` (the
/// recorded flags, these over them), or `--controller-cmd` / `--controller-fmu`.
fn open_loop(a: &ReplayArgs, rec: &Recording, mut spec: RunSpec) -> Result<ReplayReport> {
    // The replay is the plant, in this domain: the controller joins it here.
    (spec.transport, spec.relay_endpoint) = (crate::spec::LoopTransport::Local, None);
    if let Some(flags) = &a.controller_flags {
        spec.controller = controller_over(&spec.controller, flags)?;
        // Our controller's flags: ours answers, whoever answered in the recording.
        spec.under_test = crate::spec::UnderTest::default();
    }
    spec.under_test = a.under_test.over(&spec.under_test);
    let launch = spec.prepare()?.launch;
    let r = replay::open_loop(rec, &launch, a.tolerance_nm, Duration::from_secs_f64(a.timeout_s))?;
    println!(
        "open loop: {} samples, {} answers compared, {} outside ±{} N·m ({:.3e}); first divergent tick {}; largest difference {:.3e} N·m at tick {}",
        r.samples,
        r.compared,
        r.outside,
        r.tolerance_nm,
        r.share_outside,
        r.first_divergent_tick.map_or("none".into(), |t| t.to_string()),
        r.max_abs_diff_nm,
        r.max_at_tick.map_or("-".into(), |t| t.to_string())
    );
    print_skips(&r);
    let recording = a.recording.display().to_string();
    Ok(ReplayReport { recording, mode: "open-loop".into(), passed: r.passed(), open_loop: Some(r), resim: None })
}

/// The resimulation, printed.
fn resim(a: &ReplayArgs, rec: &Recording, spec: RunSpec, out: &Path) -> Result<ReplayReport> {
    let r = rerun(rec, spec, out)?;
    let said = |first: Option<u64>| first.map_or("identical".into(), |t| format!("diverge at {t}"));
    println!(
        "resim: samples {} (sha256 {} / {}), commands {} (sha256 {} / {})",
        said(r.sensor_first_divergent),
        &r.sensor_sha256[0][..16],
        &r.sensor_sha256[1][..16],
        said(r.command_first_divergent),
        &r.command_sha256[0][..16],
        &r.command_sha256[1][..16]
    );
    let passed = r.sensor_first_divergent.is_none() && r.command_first_divergent.is_none();
    let recording = a.recording.display().to_string();
    Ok(ReplayReport { recording, mode: "resim".into(), passed, open_loop: None, resim: Some(r) })
}

/// How the samples the recorded controller did not answer were delivered, and what the
/// replayed controller did with them.
fn print_skips(r: &OpenLoopReport) {
    if r.skipped_as_recorded + r.lost_as_recorded > 0 {
        let counted = r.replayed_samples_skipped.map_or("wrote no summary".into(), |n| format!("skipped {n}"));
        println!(
            "  skipped as recorded: {} samples delivered as a backlog, {} never met (overwritten in the recorded controller's buffer); the replayed controller {counted}",
            r.skipped_as_recorded, r.lost_as_recorded
        );
    }
    if let Some(t) = r.first_skip_divergent_tick {
        println!(
            "  skips diverge: {} samples recorded as skipped were answered, the first at tick {t}",
            r.skips_differing
        );
    }
    let u = &r.undetermined;
    if let Some(t) = u.first_tick {
        println!(
            "  not compared: {} samples the recording cannot tell were answered ({} after the last answer, {} where commands are missing, {} after a controller restart), the first at tick {t}",
            u.total(),
            u.after_last_answer,
            u.commands_missing,
            u.controller_restarted
        );
    }
}

/// The recording's run spec: `hil run --record`'s (`spec.toml`), or for a recording of `plant
/// run --record` (no spec), the plant's recorded arguments on `hil run`'s defaults, enough for
/// open loop.
fn recorded_spec(rec: &Recording, mode: ReplayMode) -> Result<RunSpec> {
    if rec.holds("spec.toml") {
        let text = rec.attached_text("spec.toml").map_err(bad_input)?;
        let table: toml::Table =
            toml::from_str(text).map_err(|e| bad_input(anyhow!("the recording's spec.toml: {e}")))?;
        return crate::spec::over(&RunSpec::defaults()?, table, &[], "the recording's spec.toml")
            .map(CheckedSpec::into_inner);
    }
    if !rec.holds(PLANT_RUN) {
        return Err(bad_input(anyhow!(
            "the recording holds neither hil run's spec (spec.toml) nor plant run's arguments ({PLANT_RUN}): record with hil run --record or plant run --record"
        )));
    }
    if mode == ReplayMode::Resim {
        return Err(bad_input(anyhow!(
            "--mode resim re-runs a recording's hil run spec (spec.toml); this one was made by plant run --record, whose controller the recording does not name: replay it open loop (the default)"
        )));
    }
    let text = rec.attached_text(PLANT_RUN).map_err(bad_input)?;
    let p: plant::cli::RunArgs =
        serde_json::from_str(text).map_err(|e| bad_input(anyhow!("the recording's {PLANT_RUN}: {e}")))?;
    let mut spec = RunSpec::defaults()?;
    (spec.rate_hz, spec.duration_s, spec.lockstep, spec.settle_s) = (p.rate_hz, p.duration_s, p.lockstep, p.settle_s);
    (spec.excitation, spec.faults, spec.config, spec.safe_torque_nm) =
        (p.excitation, p.faults, p.config, p.safe_torque_nm);
    println!(
        "replay: a plant run recording (no hil run spec, and the recording does not name the controller's law): the controller is ours as hil run starts it by default, unless --controller-flags or --controller-cmd say otherwise"
    );
    Ok(spec)
}

/// The attachment `plant run --record` writes its arguments to.
const PLANT_RUN: &str = "plant-run.json";

/// The spec's files restored from the recording's attachments into `out` (nothing is read from
/// disk but the recording): the timeline and fault files by their names, the parameter file
/// from the parameters the plant ran with (`params.json`).
fn restore_files(rec: &Recording, spec: &mut RunSpec, out: &Path) -> Result<()> {
    let restore = |path: &Option<PathBuf>| -> Result<Option<PathBuf>> {
        let Some(p) = path else { return Ok(None) };
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let to = out.join(format!("recorded-{name}"));
        bridge_runtime::files::write_atomic(&to, rec.attached_text(&name)?.as_bytes())?;
        Ok(Some(to))
    };
    (spec.excitation.timeline, spec.faults.faults) =
        (restore(&spec.excitation.timeline)?, restore(&spec.faults.faults)?);
    if spec.config.is_some() {
        let params: plant::Params = serde_json::from_str(rec.attached_text("params.json")?)
            .map_err(|e| anyhow!("the recording's attachment params.json: {e}"))?;
        params.validate().map_err(|e| anyhow!("the recording's attachment params.json: {e}"))?;
        let to = out.join("recorded-params.toml");
        bridge_runtime::files::write_atomic(&to, params.to_toml().as_bytes())?;
        spec.config = Some(to);
    }
    Ok(())
}

/// The controller's mode flags, as `--controller-flags` gives them.
#[derive(clap::Parser)]
#[command(name = "--controller-flags")]
struct ControllerFlags {
    #[command(flatten)]
    mode: controller::cli::ModeArgs,
}

/// The recorded controller's flags, the given ones (parsed by the controller's own flags' type,
/// bad input if they do not parse) over them.
fn controller_over(recorded: &controller::cli::ModeArgs, flags: &str) -> Result<controller::cli::ModeArgs> {
    use clap::{CommandFactory, FromArgMatches};
    let words = std::iter::once("--controller-flags").chain(flags.split_whitespace());
    let matches = ControllerFlags::command().try_get_matches_from(words).map_err(|e| {
        bad_input(anyhow!("--controller-flags: {}", bridge_runtime::cli::one_line(&e.render().to_string())))
    })?;
    let given = serde_json::to_value(ControllerFlags::from_arg_matches(&matches)?.mode)?;
    let mut merged = serde_json::to_value(recorded)?;
    for id in
        matches.ids().filter(|id| matches.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine))
    {
        if let (Some(v), Some(slot)) = (given.get(id.as_str()), merged.get_mut(id.as_str())) {
            *slot = v.clone();
        }
    }
    Ok(serde_json::from_value(merged)?)
}

/// Re-runs a lock-step recording from its spec (its files restored) and compares the streams.
fn rerun(rec: &Recording, mut spec: RunSpec, out: &Path) -> Result<ResimReport> {
    if !spec.lockstep {
        return Err(bad_input(anyhow!("--mode resim re-runs a lock-step recording; this one ran in real time")));
    }
    let again = out.join("resim.mcap");
    spec.record = Some(again.clone());
    let summary = crate::cmd::run::execute(&spec.checked()?, false)?;
    let new = Recording::read(&again)?;
    Ok(replay::compare_streams(rec, &new, summary.dir))
}

/// The replay as a scenario's result, for JUnit: one check per stream compared.
fn as_scenario(r: &ReplayReport, out: &Path, wall_s: f64) -> ScenarioResult {
    let check = |name: &str, kind: &str, measured: f64, passed: bool| CheckResult {
        name: name.into(),
        check: kind.into(),
        from_s: 0.0,
        to_s: 0.0,
        measured: Some(measured),
        bound: 0.0,
        relation: Relation::AtMost,
        unit: String::new(),
        passed,
        note: None,
        evidence: None,
        recording: None,
    };
    let mut checks = Vec::new();
    if let Some(o) = &r.open_loop {
        checks.push(check("commands as recorded", "replay_open_loop", o.outside as f64, o.outside == 0));
        let skips = o.skips_differing == 0 && o.replayed_samples_skipped.is_none_or(|n| n == o.skipped_as_recorded);
        checks.push(check("skips as recorded", "replay_open_loop", o.skips_differing as f64, skips));
    }
    if let Some(s) = &r.resim {
        checks.push(check(
            "samples as recorded",
            "replay_resim",
            f64::from(u8::from(s.sensor_first_divergent.is_some())),
            s.sensor_first_divergent.is_none(),
        ));
        checks.push(check(
            "commands as recorded",
            "replay_resim",
            f64::from(u8::from(s.command_first_divergent.is_some())),
            s.command_first_divergent.is_none(),
        ));
    }
    ScenarioResult {
        file: r.recording.clone(),
        name: format!("replay {} ({})", r.recording, r.mode),
        dir: out.display().to_string(),
        realtime: false,
        wall_s,
        error: None,
        events: Vec::new(),
        checks,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_the_spec_names_comes_from_the_recording_or_the_error_names_the_attachment() {
        let out = std::env::temp_dir().join(format!("hil-replay-restore-{}", std::process::id()));
        std::fs::create_dir_all(&out).unwrap();
        let mut spec = RunSpec::defaults().unwrap();
        spec.faults.faults = Some("gone/f.toml".into());
        let mut rec = Recording::default();
        let e = restore_files(&rec, &mut spec.clone(), &out).unwrap_err().to_string();
        assert_eq!(e, "the recording does not hold its attachment f.toml");
        rec.attachments.push(("f.toml".into(), "application/toml".into(), vec![0xff, 0xfe]));
        let e = restore_files(&rec, &mut spec.clone(), &out).unwrap_err().to_string();
        assert!(e.starts_with("the recording's attachment f.toml is not text"), "{e}");
        rec.attachments[0].2 = b"seed = 3\n".to_vec();
        restore_files(&rec, &mut spec, &out).unwrap();
        let restored = spec.faults.faults.take().unwrap();
        assert_eq!(
            (restored.clone(), std::fs::read_to_string(&restored).unwrap()),
            (out.join("recorded-f.toml"), "seed = 3\n".into())
        );
        // The parameters come from params.json, whatever file the run read them from.
        spec.config = Some("gone/stiff.toml".into());
        let e = restore_files(&rec, &mut spec, &out).unwrap_err().to_string();
        assert_eq!(e, "the recording does not hold its attachment params.json");
        std::fs::remove_dir_all(&out).unwrap();
    }
}
