//! `hil test` (issue #21) with the real processes: the shipped suite passes with our controller
//! and its JUnit report has a testcase per expectation; a controller that holds a constant
//! torque fails the reduction checks, each with its measured value and evidence; the library
//! gives the CLI's verdicts and values to the last digit; bad scenarios exit 2 with one line,
//! before anything runs.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::path::{Path, PathBuf};

use common::*;
use hil::Scenario;
use hil::scenario::TestReport;

fn suite() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

fn report(path: &Path) -> TestReport {
    bridge_runtime::files::read_json(path).unwrap()
}

#[test]
fn the_shipped_suite_passes_and_its_junit_report_has_a_testcase_per_expectation() {
    let _turn = one_at_a_time();
    let dir = scratch("suite");
    let (junit, out) = (dir.join("r.xml"), dir.join("runs"));
    let (code, text) =
        hil(&["test", suite().to_str().unwrap(), "--junit", junit.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let expectations: usize =
        std::fs::read_dir(suite()).unwrap().map(|e| Scenario::load(&e.unwrap().path()).unwrap().expect.len()).sum();
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(xml.matches("<testcase ").count(), expectations, "{xml}");
    assert!(expectations >= 25 && !xml.contains("<failure") && !xml.contains("<error"), "{xml}");
    let r = report(&out.join("report.json"));
    assert!(r.passed() && r.checks == expectations && r.scenarios.len() >= 7, "{r:?}");
}

#[test]
fn a_constant_torque_fails_the_reduction_checks_each_with_its_value_and_evidence() {
    let _turn = one_at_a_time();
    let dir = scratch("constant");
    let (json, out) = (dir.join("r.json"), dir.join("runs"));
    let controller = format!("{} run --mode passive --mean-torque-nm 1", bin("controller").display());
    let (code, text) = hil(&[
        "test",
        suite().join("operating-point.toml").to_str().unwrap(),
        "--controller-cmd",
        &controller,
        "--json",
        json.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{text}");
    let r = report(&json);
    let failed: Vec<_> = r.scenarios[0].checks.iter().filter(|c| !c.passed).collect();
    let kinds: Vec<&str> = failed.iter().map(|c| c.check.as_str()).collect();
    assert_eq!(kinds, ["force_rms_reduction", "fundamental_reduction_db"], "{text}");
    for c in failed {
        let m = c.measured.unwrap();
        assert!(m < c.bound, "{c:?}");
        let svg = std::fs::read_to_string(c.evidence.as_deref().unwrap()).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>") && svg.contains("<polyline"), "{svg}");
        // The Rerun recording of the same periods (tests/tests/viz.rs has the viewer verify
        // viz's recordings): an .rrd stream, by its magic bytes.
        let rrd = std::fs::read(c.recording.as_deref().unwrap()).unwrap();
        assert!(rrd.starts_with(b"RRF2") && rrd.len() > 1000, "{} bytes", rrd.len());
        assert!(text.contains(&format!("FAIL   {}: ", c.name)), "{text}");
    }
}

#[test]
fn the_rust_example_controller_keeps_the_drive_limits_through_controller_cmd() {
    let _turn = one_at_a_time();
    // controller/examples/friction_compensation.rs (cargo test builds it).
    let example = bin("hil").parent().unwrap().join("examples").join("friction_compensation");
    let dir = scratch("example");
    let (code, text) = hil(&[
        "test",
        suite().join("drive-limits.toml").to_str().unwrap(),
        "--controller-cmd",
        example.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    let r = report(&dir.join("report.json"));
    assert!(r.passed() && r.checks == 8 && r.scenarios[0].dir.contains("drive-limits"), "{r:?}");
    let summary = json(&dir.join("01-drive-limits/summary.json"));
    assert_eq!(summary["controller_cmd"].as_str(), example.to_str(), "{summary}");
}

#[test]
fn the_library_gives_the_clis_verdicts_and_values_to_the_last_digit() {
    let _turn = one_at_a_time();
    let dir = scratch("same");
    let file = suite().join("step-20-to-18.toml");
    let json = dir.join("cli.json");
    let (code, text) = hil(&[
        "test",
        file.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--out",
        dir.join("cli").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    let cli = report(&json).scenarios.remove(0);
    let lib = Scenario::load(&file).unwrap().run_in(&dir.join("lib"), &namespace("same-lib")).unwrap();
    lib.assert_passed().unwrap();
    let values = |s: &hil::scenario::ScenarioResult| {
        s.checks.iter().map(|c| (c.name.clone(), c.passed, c.measured.map(f64::to_bits))).collect::<Vec<_>>()
    };
    assert_eq!(values(&cli), values(&lib));
}

#[test]
fn bad_scenarios_exit_2_before_anything_runs_with_one_line_naming_the_key() {
    let dir = scratch("bad-scenarios");
    let run = "[run]\nduration_s = 4.0\n[[change]]\nname = \"step1\"\nat_s = 2.0\nfreq_hz = 18.0\n";
    let expect = |body: &str| format!("{run}[[expect]]\nname = \"e\"\n{body}\n");
    let kill = "[[event]]\nat_s = 1.0\naction = \"kill\"\ntarget = \"controller\"\n";
    let cases = [
        ("unknown-key", format!("speed = 3\n{run}"), "unknown field `speed`"),
        ("unknown-check", expect("check = \"pressure_peak_bar\"\nat_most = 1"), "unknown variant `pressure_peak_bar`"),
        (
            "wrong-unit",
            expect("check = \"converge_s\"\nthreshold_db = 20\nat_most_ms = 5"),
            "unknown field `at_most_ms`",
        ),
        (
            "past-the-end",
            expect("check = \"torque_peak_nm\"\nfrom_s = 1\nto_s = 5\nat_most_nm = 3"),
            "past the run's end",
        ),
        ("negative", expect("check = \"torque_rms_nm\"\nat_most_nm = -2"), "`at_most_nm` must not be negative"),
        ("no-event", expect("check = \"converge_s\"\nafter = \"step2\"\nthreshold_db = 20\nat_most_s = 1"), "`step2`"),
        ("lockstep-latency", expect("check = \"round_trip_us\"\npercentile = \"p99\"\nat_most_us = 500"), "real time"),
        ("run-key", "[run]\nlockstep = false\n".to_string(), "`run.lockstep`"),
        ("event-in-lockstep", format!("{run}{kill}restart_after_s = 0.5\n"), "set `realtime = true`"),
        ("kill-for-good", format!("realtime = true\n{run}{kill}"), "needs `restart_after_s`"),
        ("run-range", "[run]\nrate_hz = 5\n".to_string(), "--rate-hz"),
        (
            "set-no-value",
            format!("realtime = true\n{run}{}", kill.replace("kill", "set") + "parameter = \"gain\"\n"),
            "`set` needs `parameter` and `value`",
        ),
        (
            "set-of-the-plants-on-the-controller",
            format!("realtime = true\n{run}{}", kill.replace("kill", "set") + "parameter = \"freq-hz\"\nvalue = 22\n"),
            "it is the plant's parameter (`target = \"plant\"`)",
        ),
        (
            "plant-set-in-lockstep",
            format!(
                "{run}{}",
                kill.replace("kill", "set").replace("controller", "plant") + "parameter = \"freq-hz\"\nvalue = 22\n"
            ),
            "runs in real time (`realtime = true`)",
        ),
        (
            "value-on-a-kill",
            format!("realtime = true\n{run}{kill}restart_after_s = 0.5\nvalue = 1.0\n"),
            "go with `action = \"set\"` only",
        ),
    ];
    for (name, text, said) in cases {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let (code, out) = hil(&["test", path.to_str().unwrap(), "--out", dir.join("runs").to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: {out}");
        // Refused as it was read: nothing ran (how fast is in tests/MEASUREMENTS.md).
        assert!(!dir.join("runs").exists(), "{name}: a run started");
        assert!(out.trim_end().lines().count() == 1 && out.contains(said), "{name}: {out}");
    }
}
