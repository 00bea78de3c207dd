//! Lock-step determinism, and peer death and restart, with the real processes (the stress issue).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::{Duration, Instant};

use common::*;

fn digest_of(p: &serde_json::Value) -> String {
    p["channels_digest"].as_str().unwrap().to_string()
}

#[test]
fn lockstep_across_processes_equals_the_in_process_run_bit_for_bit() {
    let dir = scratch("lockstep");
    let ns = namespace("lockstep");
    let (pj, cj) = (dir.join("plant.json"), dir.join("controller.json"));
    let (plog, clog) = (dir.join("plant.log"), dir.join("controller.log"));
    let sine = ["--mode", "sine", "--mean-torque-nm", "1", "--torque-amplitude-nm", "0.58", "--torque-phase-deg", "95"];
    let mut controller_args =
        vec!["run", "--namespace", &ns, "--on-plant-end", "exit", "--summary", cj.to_str().unwrap()];
    controller_args.extend(sine);
    let mut controller = spawn("controller", &controller_args, &clog);
    let mut plant = spawn(
        "plant",
        &["run", "--namespace", &ns, "--lockstep", "--duration-s", "2", "--summary", pj.to_str().unwrap()],
        &plog,
    );
    assert_eq!(wait(&mut plant, Duration::from_secs(60), &plog), 0);
    assert_eq!(wait(&mut controller, Duration::from_secs(30), &clog), 0);
    let (p, c) = (json(&pj), json(&cj));
    assert_accounted(&p, &c);
    assert_eq!(p["lockstep"], true);
    assert_eq!(p["cycles"], 20_000);
    assert_eq!(p["deadline_misses"], 0, "lock-step waits for every answer");
    assert!(p["lockstep_steps_per_s"].as_f64().unwrap() > 0.0);

    let mode = controller::Mode::Sine { mean_nm: 1.0, amplitude_nm: 0.58, freq_hz: 20.0, phase_deg: 95.0 };
    // 0.18 mm converted as `plant run --amplitude-mm` converts it (0.18e-3 differs in the last bit).
    let excitation = plant::Excitation::Sine { amplitude_m: 0.18 * 1e-3, freq_hz: 20.0 };
    let params = plant::Params::table3();
    let spec = |mode| hil::reference::LoopSpec {
        excitation: excitation.clone(),
        mode,
        rate_hz: 10_000.0,
        ticks: 20_000,
        safe_torque: plant::realtime::SafeTorque::Fixed(0.0),
        faults: None,
    };
    let (reference, _) = hil::reference::lockstep_digest(&params, spec(mode.clone()));
    assert_eq!(digest_of(&p), format!("{:016x}", reference.0), "cross-process channels differ from in-process");
    // The check can fail: another torque phase gives other channels.
    let other = controller::Mode::Sine { mean_nm: 1.0, amplitude_nm: 0.58, freq_hz: 20.0, phase_deg: 96.0 };
    let (different, _) = hil::reference::lockstep_digest(&params, spec(other));
    assert_ne!(reference, different);
}

#[test]
fn hil_run_lockstep_checks_itself() {
    let dir = scratch("hil-lockstep");
    let ns = namespace("hil-lockstep");
    let out = std::process::Command::new(bin("hil"))
        .args(["run", "--lockstep", "--duration-s", "1", "--namespace", &ns, "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["lockstep"], true);
    assert_eq!(s["lockstep_identical"], true, "{s}");
    assert!(stdout.contains("steps/s"), "{stdout}");
}

/// Waits until `log` contains one of `needles`.
fn wait_for_log(log: &std::path::Path, needles: &[&str], timeout: Duration) -> String {
    let start = Instant::now();
    loop {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        if needles.iter().any(|n| text.contains(n)) {
            return text;
        }
        assert!(start.elapsed() < timeout, "{needles:?} not in {}:\n{text}", log.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_plant_survives_a_killed_controller_and_resumes_with_a_new_one() {
    let dir = scratch("kill-controller");
    let ns = namespace("kill-ctl");
    let pj = dir.join("plant.json");
    let plog = dir.join("plant.log");
    let c1 = dir.join("controller1.log");
    let c2 = dir.join("controller2.log");
    let c2j = dir.join("controller2.json");
    let mut plant = spawn(
        "plant",
        &["run", "--namespace", &ns, "--wait", "hybrid", "--duration-s", "6", "--summary", pj.to_str().unwrap()],
        &plog,
    );
    let passive = ["run", "--namespace", &ns, "--wait", "hybrid", "--mode", "passive", "--torque-nm", "1"];
    let mut first = spawn("controller", &passive, &c1);
    std::thread::sleep(Duration::from_millis(1500));
    first.signal(libc::SIGKILL);
    first.wait().unwrap();
    wait_for_log(&plog, &["controller silent since"], Duration::from_secs(10));
    // Dead, or already gone when another process's new node cleaned it away first.
    wait_for_log(&plog, &["controller (pid", "the controller is gone"], Duration::from_secs(10));
    // A new controller resumes the loop without restarting the plant (and without clean-up).
    let until_the_end = ["--on-plant-end", "exit", "--summary", c2j.to_str().unwrap()];
    let mut second = spawn("controller", &[&passive[..], &until_the_end].concat(), &c2);
    let resumed_after = std::fs::read_to_string(&plog).unwrap().matches("answering again").count();
    let start = Instant::now();
    while std::fs::read_to_string(&plog).unwrap().matches("answering again").count() <= resumed_after {
        assert!(start.elapsed() < Duration::from_secs(10), "the loop did not resume");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(wait(&mut plant, Duration::from_secs(60), &plog), 0);
    assert_eq!(wait(&mut second, Duration::from_secs(30), &c2), 0);
    let p = json(&pj);
    assert_eq!(p["cycles"], 60_000);
    assert!(p["outages"].as_u64().unwrap() >= 1, "{p}");
    assert!(p["broken_s"].as_f64().unwrap() > 0.1, "{p}");
    assert!(p["safe_state_ticks"].as_u64().unwrap() > 1000, "{p}");
    assert!(p["controller_deaths"].as_u64().unwrap() >= 1, "{p}");
    let c = json(&c2j);
    assert!(c["samples_before_join"].as_u64().unwrap() > 0, "it joined mid-run: {c}");
    assert!(c["commands_sent"].as_u64().unwrap() > 1000, "{c}");
    // Every tick still has its fate: on time or missed.
    assert_eq!(
        p["cycles"].as_u64(),
        Some(p["on_time_commands"].as_u64().unwrap() + p["deadline_misses"].as_u64().unwrap())
    );
}

#[test]
fn the_controller_waits_through_a_killed_plant_and_serves_a_new_one() {
    let dir = scratch("kill-plant");
    let ns = namespace("kill-plant");
    let cj = dir.join("controller.json");
    let clog = dir.join("controller.log");
    let (p1, p2) = (dir.join("plant1.log"), dir.join("plant2.log"));
    let p2j = dir.join("plant2.json");
    let mut controller = spawn(
        "controller",
        &["run", "--namespace", &ns, "--wait", "hybrid", "--plant-timeout-s", "0.2", "--summary", cj.to_str().unwrap()],
        &clog,
    );
    let mut first = spawn("plant", &["run", "--namespace", &ns, "--wait", "hybrid", "--duration-s", "30"], &p1);
    std::thread::sleep(Duration::from_millis(1500));
    first.signal(libc::SIGKILL);
    first.wait().unwrap();
    wait_for_log(&clog, &["(no end of run)"], Duration::from_secs(10));
    // A new plant starts after the kill -9 with no manual clean-up.
    let mut second = spawn(
        "plant",
        &["run", "--namespace", &ns, "--wait", "hybrid", "--duration-s", "0.5", "--summary", p2j.to_str().unwrap()],
        &p2,
    );
    assert_eq!(wait(&mut second, Duration::from_secs(30), &p2), 0);
    std::thread::sleep(Duration::from_millis(300));
    controller.signal(libc::SIGTERM);
    assert_eq!(wait(&mut controller, Duration::from_secs(10), &clog), 0);
    let c = json(&cj);
    assert_eq!(c["plant_losses"], 1, "{c}");
    assert_eq!(c["plant_runs"], 2, "{c}");
    assert_eq!(c["end_markers"], 1, "{c}");
    let p = json(&p2j);
    assert_eq!(p["cycles"], 5_000);
    assert!(p["on_time_commands"].as_u64().unwrap() > 0, "{p}");
}
