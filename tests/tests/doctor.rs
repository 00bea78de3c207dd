//! `hil doctor` (issue #24): every check has a status, the probe its figures, the verdict its
//! exit status; a loop left running in another terminal is named, makes the machine unfit, and
//! is the preflight's warning of a run started meanwhile, in its summary.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::{Duration, Instant};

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
    let report: DoctorReport = bridge::files::read_json(&json).unwrap_or_else(|e| panic!("{e}\n{text}"));
    (code, report, std::fs::read_to_string(&xml).unwrap(), text)
}

fn check<'a>(r: &'a DoctorReport, name: &str) -> &'a hil::doctor::Check {
    r.checks.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no check {name}: {r:#?}"))
}

#[test]
fn a_loop_left_running_is_named_and_the_verdict_is_the_exit_status() {
    let (dir, ns) = (scratch("doctor"), namespace("doctor"));
    let mut plant =
        spawn("plant", &["run", "--namespace", &ns, "--wait", "block", "--duration-s", "60"], &dir.join("p.log"));
    let mut controller = spawn("controller", &["run", "--namespace", &ns, "--wait", "block"], &dir.join("c.log"));
    let namespace = bridge::Namespace::new(&ns).unwrap();
    let since = Instant::now();
    while bridge::service::peer_state(&namespace, "controller").unwrap() != bridge::service::PeerState::Alive
        || bridge::service::peer_state(&namespace, "plant").unwrap() != bridge::service::PeerState::Alive
    {
        assert!(since.elapsed() < Duration::from_secs(20), "the loop did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    let (code, r, xml, text) = doctor(&dir, "busy");
    let other = check(&r, "other_loops");
    assert_eq!(other.status, Status::Fail, "{text}");
    for role in ["plant", "controller"] {
        assert!(other.detail.contains(&format!("{ns}/{role} (pid")), "{role} not named: {}", other.detail);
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
