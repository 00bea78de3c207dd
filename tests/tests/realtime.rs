//! The real-time loop with plant and controller as separate OS processes (the bridge issue).
//! No test here asserts a latency: this machine stalls for milliseconds; `hil run` reports them.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::Duration;

use bridge::sample::{Command, command_flags, sensor_flags};
use bridge::{ControllerEnd, Namespace};
use common::*;

#[test]
fn hil_run_exchanges_samples_and_accounts_for_all_of_them() {
    let dir = scratch("hil-run");
    let ns = namespace("run");
    let out = std::process::Command::new(bin("hil"))
        .args(["run", "--duration-s", "1", "--settle-s", "0.5", "--namespace", &ns, "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("all accounted"), "{stdout}");
    let s = json(&dir.join("summary.json"));
    for key in [
        "rate_hz",
        "lockstep",
        "cycles",
        "deadline_misses",
        "late_commands",
        "lost_samples",
        "plant_pid",
        "controller_pid",
    ] {
        let typed = match key {
            "lockstep" => s[key].is_boolean(),
            "rate_hz" | "duration_s" | "miss_rate" => s[key].is_f64(),
            "namespace" | "dir" | "wait" => s[key].is_string(),
            _ => s[key].is_u64(),
        };
        assert!(typed, "{key} missing or of another type: {s}");
    }
    assert_eq!(s["cycles"], 10_000);
    assert_eq!(s["rate_hz"], 10_000.0);
    assert_eq!(s["lockstep"], false);
    assert_ne!(s["plant_pid"], s["controller_pid"]);
    let rt = &s["latency_ns"]["round_trip"];
    for key in ["p50", "p99", "p999", "p9999", "max", "count"] {
        assert!(rt[key].as_u64().is_some(), "round_trip.{key}: {s}");
    }
    assert!(rt["count"].as_u64().unwrap() > 0);
    assert!(rt["p50"].as_u64().unwrap() <= rt["max"].as_u64().unwrap());
    assert_eq!(s["accounting"]["accounted"], true, "{s}");
    assert_accounted(&json(&dir.join("plant.json")), &json(&dir.join("controller.json")));
    // The percentile distributions, in HdrHistogram's text format.
    let hgrm = std::fs::read_to_string(dir.join("plant_round_trip.hgrm")).unwrap();
    assert!(hgrm.contains("Percentile TotalCount") && hgrm.contains("#[Max"), "{hgrm}");
    // The force is measured (how well it is cancelled depends on the misses of this run: the
    // lock-step tests check the figures).
    assert!(s["force"]["rms_reduction"].as_f64().is_some_and(f64::is_finite), "{s}");
}

fn plant_and_controller(test: &str, plant_first: bool) {
    let dir = scratch(test);
    let ns = namespace(test);
    let (plant_log, controller_log) = (dir.join("plant.log"), dir.join("controller.log"));
    let plant_json = dir.join("plant.json");
    let controller_json = dir.join("controller.json");
    let plant_args = ["run", "--namespace", &ns, "--duration-s", "0.5", "--summary", plant_json.to_str().unwrap()];
    let controller_args = [
        "run",
        "--namespace",
        &ns,
        "--mode",
        "passive",
        "--torque-nm",
        "1",
        "--on-plant-end",
        "exit",
        "--summary",
        controller_json.to_str().unwrap(),
    ];
    let (mut first, first_log, second_name, second_args, second_log) = if plant_first {
        (
            spawn("plant", &plant_args, &plant_log),
            plant_log.clone(),
            "controller",
            &controller_args[..],
            controller_log.clone(),
        )
    } else {
        (
            spawn("controller", &controller_args, &controller_log),
            controller_log.clone(),
            "plant",
            &plant_args[..],
            plant_log.clone(),
        )
    };
    std::thread::sleep(Duration::from_millis(700));
    let mut second = spawn(second_name, second_args, &second_log);
    assert_eq!(wait(&mut first, Duration::from_secs(30), &first_log), 0);
    assert_eq!(wait(&mut second, Duration::from_secs(30), &second_log), 0);
    let waiting = std::fs::read_to_string(&first_log).unwrap();
    assert!(waiting.contains("waiting for a"), "{waiting}");
    let (p, c) = (json(&plant_json), json(&controller_json));
    assert_eq!(p["cycles"], 5_000);
    assert_accounted(&p, &c);
    // The plant's clock started only once the controller was there: nothing was sent before it.
    assert_eq!(c["samples_before_join"], 0, "{c}");
    assert_eq!(c["end_markers"], 1);
}

#[test]
fn plant_first_then_controller() {
    plant_and_controller("plant-first", true);
}

#[test]
fn controller_first_then_plant() {
    plant_and_controller("controller-first", false);
}

#[test]
fn sigint_and_sigterm_stop_both_cleanly_with_their_summaries() {
    let dir = scratch("signals");
    let ns = namespace("signals");
    let (plant_log, controller_log) = (dir.join("plant.log"), dir.join("controller.log"));
    let (pj, cj) = (dir.join("plant.json"), dir.join("controller.json"));
    let mut plant = spawn("plant", &["run", "--namespace", &ns, "--summary", pj.to_str().unwrap()], &plant_log);
    let mut controller =
        spawn("controller", &["run", "--namespace", &ns, "--summary", cj.to_str().unwrap()], &controller_log);
    std::thread::sleep(Duration::from_millis(1500));
    plant.signal(libc::SIGINT);
    assert_eq!(wait(&mut plant, Duration::from_secs(10), &plant_log), 0);
    controller.signal(libc::SIGTERM);
    assert_eq!(wait(&mut controller, Duration::from_secs(10), &controller_log), 0);
    let (p, c) = (json(&pj), json(&cj));
    assert!(p["cycles"].as_u64().unwrap() > 0, "{p}");
    assert_accounted(&p, &c);
}

#[test]
fn bad_commands_are_rejected_counted_and_flagged() {
    // The test itself is the controller: a foreign client of the bridge that sends a NaN, an
    // infinite, an out-of-range and a never-sent-sample answer among good ones.
    bridge::service::init_logging();
    let dir = scratch("bad-commands");
    let ns = namespace("bad");
    let end = ControllerEnd::open(&Namespace::new(&ns).unwrap(), bridge::pacing::WaitMode::Spin).unwrap();
    let log = dir.join("plant.log");
    let pj = dir.join("plant.json");
    let mut plant =
        spawn("plant", &["run", "--namespace", &ns, "--duration-s", "0.3", "--summary", pj.to_str().unwrap()], &log);
    let mut sent = 0u64;
    let mut bad = 0u64;
    let mut flagged = 0u64;
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    'outer: while std::time::Instant::now() < deadline {
        while let Some(s) = end.receive_sample().unwrap() {
            if s.flags & sensor_flags::END_OF_RUN != 0 {
                break 'outer;
            }
            if s.flags & sensor_flags::HANDSHAKE != 0 {
                end.send(&Command { flags: command_flags::HANDSHAKE, ..Command::default() }).unwrap();
                continue;
            }
            if s.flags & sensor_flags::COMMAND_REJECTED != 0 {
                flagged += 1;
            }
            let (torque, answers) = match s.seq % 100 {
                10 => (f64::NAN, s.seq),
                30 => (f64::INFINITY, s.seq),
                50 => (1e6, s.seq),
                70 => (1.0, s.seq + 1_000_000),
                _ => (1.0, s.seq),
            };
            if !torque.is_finite() || torque.abs() > 100.0 || answers != s.seq {
                bad += 1;
            }
            let c = Command { answers_seq: answers, seq: sent, torque_demand_nm: torque, ..Command::default() };
            end.send(&c).unwrap();
            sent += 1;
        }
        std::hint::spin_loop();
    }
    assert_eq!(wait(&mut plant, Duration::from_secs(10), &log), 0);
    let p = json(&pj);
    // Every bad command that reached the plant was refused (a stall of this machine can make
    // the plant's buffer overflow: those are counted as lost, whichever they were).
    let (rejected, lost) = (p["rejected_commands"].as_u64().unwrap(), p["lost_commands"].as_u64().unwrap());
    assert!(rejected <= bad && rejected + lost >= bad, "{rejected} rejected, {lost} lost, {bad} bad: {p}");
    // Enough of each kind were sent (4 in every 100 samples the test received: a stall that
    // overflows its own buffer leaves it fewer samples to answer).
    assert!(bad >= 40, "{bad}");
    assert!(flagged > 0 && flagged <= bad, "{flagged} of {bad}");
    assert_eq!(p["commands_received"].as_u64().unwrap() + p["lost_commands"].as_u64().unwrap(), sent, "{p}");
}

#[test]
fn hil_services_lists_a_live_namespace() {
    let dir = scratch("services");
    let ns = namespace("services");
    let log = dir.join("plant.log");
    let mut plant = spawn("plant", &["run", "--namespace", &ns], &log);
    std::thread::sleep(Duration::from_millis(700));
    let out = std::process::Command::new(bin("hil")).args(["services", "--namespace", &ns, "--json"]).output().unwrap();
    plant.signal(libc::SIGTERM);
    assert_eq!(wait(&mut plant, Duration::from_secs(10), &log), 0);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: Vec<&str> = v["services"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
    for leaf in ["sensor", "command", "sensor_ready"] {
        assert!(names.contains(&format!("{ns}/{leaf}").as_str()), "{leaf} not in {names:?}");
    }
    let sensor = v["services"].as_array().unwrap().iter().find(|s| s["name"] == format!("{ns}/sensor")).unwrap();
    assert_eq!(sensor["payload"], "resonant_eha::SensorSample::v1");
    let nodes = v["nodes"].as_array().unwrap();
    assert!(nodes.iter().any(|n| n["name"] == format!("{ns}/plant") && n["state"] == "alive"), "{nodes:?}");
}

#[test]
fn every_wait_mode_keeps_the_loop_running_and_accounted() {
    // `block` once hung here: iceoryx2 0.10 waits forever on a timeout under 1 µs.
    for wait_mode in ["block", "hybrid"] {
        let dir = scratch(&format!("wait-{wait_mode}"));
        let ns = namespace(&format!("wait-{wait_mode}"));
        let (log, run) = (dir.join("hil.log"), dir.join("run"));
        let out = run.to_str().unwrap();
        let args = ["run", "--duration-s", "1", "--settle-s", "0.5", "--viz", "none", "--wait", wait_mode];
        let mut hil = spawn("hil", &[&args[..], &["--namespace", &ns, "--out", out]].concat(), &log);
        assert_eq!(wait(&mut hil, Duration::from_secs(60), &log), 0, "hil run --wait {wait_mode}");
        let s = json(&run.join("summary.json"));
        assert_eq!(s["cycles"], 10_000, "{s}");
        assert_eq!(s["accounting"]["accounted"], true, "{s}");
        let answered = s["cycles"].as_u64().unwrap() - s["deadline_misses"].as_u64().unwrap();
        assert!(answered > 0, "--wait {wait_mode}: no command applied: {s}");
    }
}
