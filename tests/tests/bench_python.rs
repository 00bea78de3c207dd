//! The bench from Python (issue #21): `resonant_eha.bench` and its pytest plugin drive the `hil`
//! binary; the same scenario gives the CLI's verdicts and, in lock-step, its measured values to
//! the last digit; the plugin's JUnit report has a testcase per expectation; a bad scenario is
//! a `BenchError` with the bench's one line.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::path::Path;
use std::process::Command;

use common::*;
use hil::scenario::{Scenario, TestReport};

fn suite() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

/// `python -c SCRIPT ARGS...` with `HIL_BIN_DIR` naming our binaries' folder; its stdout, or a
/// failure with both.
fn python_script(script: &str, args: &[&str], cwd: &Path) -> String {
    let out = Command::new(python())
        .arg("-c")
        .arg(script)
        .args(args)
        .env(bridge::env::BIN_DIR, bin("hil").parent().unwrap())
        .current_dir(cwd)
        .output()
        .unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "python: {stdout}\n{stderr}");
    stdout.into_owned()
}

#[test]
fn python_gives_the_clis_verdicts_and_lock_step_values_to_the_last_digit() {
    let _turn = one_at_a_time();
    let dir = scratch("bench-python-same");
    let file = suite().join("step-20-to-18.toml");
    let json = dir.join("cli.json");
    let junit = dir.join("r.xml");
    let (code, text) = hil(&[
        "test",
        file.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
        "--out",
        dir.join("cli").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    let cli: TestReport = bridge_runtime::files::read_json(&json).unwrap();
    // A JUnit reader of PyPI's reads the CLI's report: a case per expectation, named as its.
    let out = Command::new(python()).args(["-m", "pip", "install", "--quiet", "junitparser"]).output().unwrap();
    assert!(out.status.success(), "pip install junitparser: {}", String::from_utf8_lossy(&out.stderr));
    let script = "import sys, junitparser\nfor suite in junitparser.JUnitXml.fromfile(sys.argv[1]):\n    for case in suite:\n        print(suite.name, '|', case.classname, '|', case.name, '|', case.is_passed)";
    let cases = python_script(script, &[junit.to_str().unwrap()], &dir);
    let names: Vec<String> = cli.scenarios[0]
        .checks
        .iter()
        .map(|c| format!("20 to 18 Hz step | 20 to 18 Hz step | {} | True", c.name))
        .collect();
    assert_eq!(cases.lines().collect::<Vec<_>>(), names, "{cases}");
    // The same scenario as a dict of its keys, written back as TOML by the bench.
    let script = r#"
import sys, tomllib
from resonant_eha import bench
doc = tomllib.loads(open(sys.argv[1]).read())
r = bench.test(doc, out=sys.argv[2])
r.assert_passed()
for c in r.checks:
    print(f"{c.name}\t{c.passed}\t{c.measured!r}")
"#;
    let out = python_script(script, &[file.to_str().unwrap(), dir.join("py").to_str().unwrap()], &dir);
    let python: Vec<(String, bool, u64)> = out
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            (f[0].to_string(), f[1] == "True", f[2].parse::<f64>().unwrap().to_bits())
        })
        .collect();
    let rust: Vec<(String, bool, u64)> =
        cli.scenarios[0].checks.iter().map(|c| (c.name.clone(), c.passed, c.measured.unwrap().to_bits())).collect();
    assert_eq!(python, rust, "{out}");
}

#[test]
fn pytest_collects_a_test_per_expectation_and_a_bad_scenario_is_the_benchs_one_line() {
    let _turn = one_at_a_time();
    let dir = scratch("bench-pytest");
    let junit = dir.join("r.xml");
    let out = Command::new(python())
        .args(["-m", "pytest", "-p", "no:cacheprovider", "-q", "--hil-scenarios"])
        .arg(suite())
        .arg("--hil")
        .arg(bin("hil"))
        .arg("--hil-out")
        .arg(dir.join("runs"))
        .arg("--junitxml")
        .arg(&junit)
        .current_dir(&dir)
        .output()
        .unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{text}");
    let expectations: usize =
        std::fs::read_dir(suite()).unwrap().map(|e| Scenario::load(&e.unwrap().path()).unwrap().expect.len()).sum();
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(xml.matches("<testcase ").count(), expectations, "{xml}");
    assert!(!xml.contains("<failure") && text.contains(&format!("{expectations} passed")), "{text}");
    // A bad scenario from a dict: the bench's line, naming the key.
    let script = r#"
from resonant_eha import bench
try:
    bench.test({"run": {"duration_s": 2.0}, "expect": [{"name": "e", "check": "converge_s", "threshold_db": 20, "at_most_ms": 5}]})
except bench.BenchError as e:
    print(e.status, e)
"#;
    let out = python_script(script, &[], &dir);
    assert!(
        out.starts_with("2 hil: error:") && out.contains("unknown field `at_most_ms`") && out.lines().count() == 1,
        "{out}"
    );
    // A run from a dict of its spec's keys: its summary's keys as attributes.
    let script = r#"
import sys
from resonant_eha import bench
r = bench.run({"duration_s": 0.5, "rate_hz": 2000.0, "lockstep": True, "viz": "none"}, out=sys.argv[1])
print(r.accounting.accounted, r.lockstep_identical, r.plant.cycles, r.spec.rate_hz)
"#;
    let out = python_script(script, &[dir.join("run").to_str().unwrap()], &dir);
    assert_eq!(out.trim(), "True True 1000 2000.0", "{out}");
    // The same with our law as an FMU under test (`controller export-fmu`).
    let fmu = dir.join("adaptive.fmu");
    let o = Command::new(bin("controller")).arg("export-fmu").arg(&fmu).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let script = r#"
import sys
from resonant_eha import bench
r = bench.run({"duration_s": 0.5, "rate_hz": 2000.0, "lockstep": True, "viz": "none"}, out=sys.argv[1],
              controller_fmu=sys.argv[2])
print(r.accounting.accounted, r.controller_fmu == sys.argv[2], r.plant.cycles)
"#;
    let out = python_script(script, &[dir.join("fmu-run").to_str().unwrap(), fmu.to_str().unwrap()], &dir);
    assert_eq!(out.trim(), "True True 1000", "{out}");
}
