//! `hil doctor` (issue #24): every check has a status, the probe its figures, the verdict its
//! exit status; a loop left running in another terminal is named, makes the machine unfit, and
//! is the preflight's warning of a run started meanwhile, in its summary.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::Duration;

use common::*;
use hil::doctor::{DoctorReport, Status};

/// `hil doctor` at 1 kHz, blocking, for 0.3 s; its exit code, report and JUnit XML.
fn doctor(dir: &std::path::Path, tag: &str) -> (i32, DoctorReport, String, String) {
    let (json, xml) = (dir.join(format!("{tag}.json")), dir.join(format!("{tag}.xml")));
    let (code, text) = hil(&[
        "doctor",
        "--rate-hz",
        "1000",
        "--duration-s",
        "0.3",
        "--wait",
        "block",
        "--json",
        json.to_str().unwrap(),
        "--junit",
        xml.to_str().unwrap(),
    ]);
    let report: DoctorReport = bridge_runtime::files::read_json(&json).unwrap_or_else(|e| panic!("{e}\n{text}"));
    (code, report, std::fs::read_to_string(&xml).unwrap(), text)
}

fn check<'a>(r: &'a DoctorReport, name: &str) -> &'a hil::doctor::Check {
    r.checks.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no check {name}: {r:#?}"))
}

#[test]
fn a_loop_left_running_is_named_and_the_verdict_is_the_exit_status() {
    let (dir, ns) = (scratch("doctor"), namespace("doctor"));
    // In a domain of its own: the doctor (in the default one) looks in every domain.
    let domain = format!("dr{}", std::process::id());
    let _domain = TestDomain::new(&domain);
    let args = ["run", "--namespace", &ns, "--domain", &domain, "--wait", "block"];
    let mut plant = spawn("plant", &[&args[..], &["--duration-s", "60"]].concat(), &dir.join("p.log"));
    let mut controller = spawn("controller", &args, &dir.join("c.log"));
    wait_for_text(&dir.join("p.log"), ": running", 0, Duration::from_secs(20));
    let (code, r, xml, text) = doctor(&dir, "busy");
    let other = check(&r, "other_loops");
    assert_eq!(other.status, Status::Fail, "{text}");
    for role in ["plant", "controller"] {
        let named = format!(
            "{ns}/{role} (pid {}, domain {domain})",
            [plant.pid(), controller.pid()][usize::from(role == "controller")]
        );
        assert!(other.detail.contains(&named), "{named} not named: {}", other.detail);
    }
    assert!(!r.fit && r.verdict.contains("other_loops") && code == 1, "{code}\n{text}");
    assert!(xml.contains("name=\"other_loops\"><failure") && xml.contains("name=\"verdict\"><failure"), "{xml}");
    // Every knob of the list, each with a status, and a fix wherever it warns or fails.
    let names: Vec<&str> = r.checks.iter().map(|c| c.name.as_str()).collect();
    let expected = [
        "preempt_rt",
        "isolated_cpus",
        "cpufreq_governor",
        "rt_throttling",
        "rlimits",
        "smt",
        "transparent_hugepages",
        "irqbalance",
        "cpu_dma_latency",
        "cpus",
        "other_loops",
        "stale_files",
        "iceoryx2_config",
        "loop_cpus",
    ];
    assert_eq!(names, expected, "{text}");
    assert!(r.checks.iter().filter(|c| matches!(c.status, Status::Warn | Status::Fail)).all(|c| c.fix.is_some()));
    assert_eq!((r.probe.periods, r.probe.wait.as_str()), (300, "block"), "{text}");
    assert!(r.probe.p50_us <= r.probe.p99_us && r.probe.p99_us <= r.probe.p999_us && r.probe.p999_us <= r.probe.max_us);
    // cyclictest where it is installed (rt-tests), with the probe's interval and count.
    if let Some(c) = &r.cyclictest {
        assert_eq!(c.periods, 300, "{c:?}");
    }
    // A run meanwhile says so before it starts, and records it.
    let run = dir.join("run");
    let (code, text) =
        hil(&["run", "--rate-hz", "100000", "--duration-s", "0.2", "--viz", "none", "--out", run.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let (warned, started) = (text.find("preflight: fail other_loops").unwrap_or(usize::MAX), text.find("cycles"));
    assert!(started.is_some_and(|s| warned < s), "no preflight line before the run:\n{text}");
    let pre = json(&run.join("summary.json"))["preflight"].clone();
    let other = pre.as_array().unwrap().iter().find(|c| c["name"] == "other_loops").unwrap().clone();
    assert_eq!(other["status"], "fail", "{pre}");
    assert!(other["detail"].as_str().unwrap().contains(&format!("{ns}/plant (pid")), "{pre}");
    plant.signal(libc::SIGTERM);
    controller.signal(libc::SIGTERM);
    plant.wait().unwrap();
    controller.wait().unwrap();
    // Gone: the namespace is no longer named, and the exit status is the verdict's.
    let (code, r, _, text) = doctor(&dir, "quiet");
    assert!(!check(&r, "other_loops").detail.contains(&format!("{ns}/plant (pid")), "{text}");
    assert_eq!(code == 0, r.fit, "{code}: {}\n{text}", r.verdict);
}

#[test]
fn a_killed_loops_files_are_stale_until_doctor_cleans_them() {
    let (dir, ns) = (scratch("doctor-stale"), namespace("stale"));
    let domain = format!("st{}", std::process::id());
    let _domain = TestDomain::new(&domain);
    let log = dir.join("p.log");
    let mut plant = spawn("plant", &["run", "--namespace", &ns, "--domain", &domain, "--wait", "block"], &log);
    wait_for_text(&log, "waiting for a controller", 0, Duration::from_secs(20));
    plant.signal(libc::SIGKILL);
    plant.wait().unwrap();
    let stale = |args: &[&str]| {
        let (_, text) = hil(&[&["doctor", "--duration-s", "0.1", "--wait", "block"], args].concat());
        let line = text.lines().find(|l| l.contains("stale_files")).unwrap_or_default().to_string();
        (line, text)
    };
    let (line, text) = stale(&[]);
    assert!(line.starts_with("warn") && line.contains(&format!("{domain} (1 dead nodes")), "{text}");
    let (line, text) = stale(&["--clean"]);
    assert!(text.contains(&format!("clean: {ns}/plant (pid {}, domain {domain}): removed", plant.pid())), "{text}");
    assert!(!line.contains(&domain), "{text}");
}

/// `hil run` in lock-step with `args`, under `taskset -c CPUS`; the summary.
fn auto_run(dir: &std::path::Path, cpus: &str, args: &[&str]) -> (serde_json::Value, String) {
    let out = std::process::Command::new("taskset")
        .args(["-c", cpus])
        .arg(bin("hil"))
        .args(["run", "--lockstep", "--duration-s", "0.2", "--rate-hz", "1000"])
        .args(["--out", dir.to_str().unwrap()])
        .args(args)
        .output()
        .unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{text}");
    (json(&dir.join("summary.json")), text)
}

#[test]
fn wait_auto_spins_only_where_each_process_has_a_cpu_and_says_which_it_chose() {
    let dir = scratch("doctor-auto");
    // Two CPUs, the plant and the controller: a CPU each.
    let (s, text) = auto_run(&dir.join("two"), "0-1", &["--viz", "none", "--wait", "auto"]);
    assert_eq!((s["wait"].as_str(), s["wait_choice"]["chosen"].as_str()), (Some("spin"), Some("spin")), "{text}");
    assert!(
        text.contains(
            "wait: auto chose spin for the lock-step hand-offs: plant and controller have a CPU each (2 of 2)"
        ),
        "{text}"
    );
    assert_eq!(s["spec"]["wait"], "auto", "{s}");
    // One CPU, or viz as a third process on two: they would take turns, so both block.
    let (s, text) = auto_run(&dir.join("one"), "0", &["--viz", "none"]);
    assert_eq!((s["wait"].as_str(), s["controller"]["wait"].as_str()), (Some("block"), Some("block")), "{text}");
    assert_eq!(s["wait_choice"]["reason"], "plant and controller need 2 CPUs; the run may use 1", "{s}");
    let (s, text) = auto_run(&dir.join("viz"), "0-1", &["--viz", "save", "--wait", "auto"]);
    assert_eq!(s["wait_choice"]["processes"], serde_json::json!(["plant", "controller", "viz"]), "{text}");
    assert_eq!(s["wait"], "block", "{text}");
    // A mode asked for is that mode, and nothing was chosen.
    let (s, _) = auto_run(&dir.join("asked"), "0", &["--viz", "none", "--wait", "spin"]);
    assert_eq!((s["wait"].as_str(), &s["wait_choice"]), (Some("spin"), &serde_json::Value::Null), "{s}");
}
