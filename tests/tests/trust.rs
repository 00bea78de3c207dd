//! Cases where the bench gave a wrong figure, lost a result or crashed (issue #11), each reversed
//! with the real processes: signals in every wait mode, a controller outliving its plant, a
//! viewer killed mid-run, commands that carry a wrong flag or number, a stopped plant, and
//! samples that repeat or carry an unknown flag.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::{Duration, Instant};

use bridge::pacing::WaitMode;
use bridge::sample::{Command, command_flags, sensor_flags};
use bridge::{ControllerEnd, Namespace};
use common::*;

#[test]
fn every_wait_mode_stops_on_sigint_and_sigterm_with_status_0_and_its_summary() {
    for wait_mode in ["spin", "block", "hybrid"] {
        let dir = scratch(&format!("signals-{wait_mode}"));
        let ns = namespace(&format!("sig-{wait_mode}"));
        let (plant_log, controller_log) = (dir.join("plant.log"), dir.join("controller.log"));
        let (pj, cj) = (dir.join("plant.json"), dir.join("controller.json"));
        let mut plant = spawn(
            "plant",
            &["run", "--namespace", &ns, "--wait", wait_mode, "--rate-hz", "1000", "--summary", pj.to_str().unwrap()],
            &plant_log,
        );
        let mut controller = spawn(
            "controller",
            &["run", "--namespace", &ns, "--wait", wait_mode, "--summary", cj.to_str().unwrap()],
            &controller_log,
        );
        std::thread::sleep(Duration::from_millis(1500));
        plant.signal(libc::SIGINT);
        assert_eq!(wait(&mut plant, Duration::from_secs(10), &plant_log), 0, "plant, --wait {wait_mode}");
        // The controller now waits for a plant that is not there: a blocking wait, in block mode.
        std::thread::sleep(Duration::from_millis(300));
        controller.signal(libc::SIGTERM);
        assert_eq!(
            wait(&mut controller, Duration::from_secs(10), &controller_log),
            0,
            "controller, --wait {wait_mode}"
        );
        let (p, c) = (json(&pj), json(&cj));
        assert!(p["cycles"].as_u64().unwrap() > 100, "--wait {wait_mode}: {p}");
        assert_accounted(&p, &c);
    }
}

#[test]
fn a_controller_that_outlives_its_plant_gives_the_next_one_a_clean_account() {
    let dir = scratch("two-plants");
    let ns = namespace("two-plants");
    let clog = dir.join("controller.log");
    let cj = dir.join("controller.json");
    let mut controller = spawn("controller", &["run", "--namespace", &ns, "--summary", cj.to_str().unwrap()], &clog);
    for run in ["plant1", "plant2"] {
        let (log, pj) = (dir.join(format!("{run}.log")), dir.join(format!("{run}.json")));
        let args =
            ["run", "--namespace", &ns, "--rate-hz", "1000", "--duration-s", "1.5", "--summary", pj.to_str().unwrap()];
        let mut plant = spawn("plant", &args, &log);
        assert_eq!(wait(&mut plant, Duration::from_secs(30), &log), 0, "{run}");
        let p = json(&pj);
        // Before: the second plant reported the first one's 1500 commands as lost.
        assert_eq!(p["lost_commands"], 0, "{run}: {p}");
        assert_eq!(p["cycles"], 1500, "{run}: {p}");
        assert!(p["commands_received"].as_u64().unwrap() > 0, "{run}: {p}");
    }
    controller.signal(libc::SIGTERM);
    assert_eq!(wait(&mut controller, Duration::from_secs(10), &clog), 0);
    let c = json(&cj);
    assert_eq!(c["plant_runs"], 2, "{c}");
    assert_eq!(c["end_markers"], 2, "{c}");
}

#[test]
fn hil_run_keeps_its_summary_when_the_viewer_is_killed() {
    let dir = scratch("viz-killed");
    let ns = namespace("viz-killed");
    let log = dir.join("hil.log");
    let mut hil = spawn("hil", &["run", "--duration-s", "3", "--namespace", &ns, "--out", dir.to_str().unwrap()], &log);
    let viz_pid = node_pid(&ns, "viz");
    std::thread::sleep(Duration::from_millis(1000));
    // SAFETY: kill(2) with a valid signal on the pid of viz, a grandchild of this test.
    unsafe { libc::kill(viz_pid, libc::SIGKILL) };
    assert_eq!(wait(&mut hil, Duration::from_secs(90), &log), 0, "{}", std::fs::read_to_string(&log).unwrap());
    let s = json(&dir.join("summary.json"));
    assert!(s["viz_error"].as_str().is_some_and(|e| e.contains("viz failed")), "{s}");
    assert!(s["viz"].is_null(), "{s}");
    assert_eq!(s["accounting"]["accounted"], true, "{s}");
}

#[test]
fn commands_with_a_wrong_flag_or_a_repeated_number_land_in_their_own_bucket() {
    // The test is the controller: among good commands it sends one with the handshake bit, one
    // with an unknown bit, one with a non-zero `reserved`, and one twice.
    bridge::service::init_logging();
    let dir = scratch("wrong-commands");
    let ns = namespace("wrong");
    let end = ControllerEnd::open(&Namespace::new(&ns).unwrap(), WaitMode::Spin).unwrap();
    let (log, pj) = (dir.join("plant.log"), dir.join("plant.json"));
    // Lock-step: the plant waits for each answer, so the controller never has a backlog to send
    // in a burst larger than the plant's command buffer (which a loaded machine could make in
    // real time, and the plant would rightly count as lost).
    let pj_arg = pj.to_str().unwrap();
    let args = ["run", "--namespace", &ns, "--lockstep", "--rate-hz", "1000", "--duration-s", "1", "--summary", pj_arg];
    let mut plant = spawn("plant", &args, &log);
    let (mut seq, mut wrong, mut repeated) = (0u64, 0u64, 0u64);
    serve_lockstep(&end, Duration::from_secs(30), |s| {
        let mut c = Command { answers_seq: s.seq, seq, torque_demand_nm: 1.0, ..Command::default() };
        match s.seq % 50 {
            10 => c.flags = command_flags::HANDSHAKE,
            20 => c.flags = 1 << 7,
            30 => c.reserved = 7,
            _ => {}
        }
        wrong += u64::from(matches!(s.seq % 50, 10 | 20 | 30));
        seq += 1;
        // One in fifty is sent twice.
        let twice = s.seq % 50 == 40;
        repeated += u64::from(twice);
        if twice { vec![c, c] } else { vec![c] }
    });
    assert_eq!(wait(&mut plant, Duration::from_secs(10), &log), 0);
    let p: bridge::summary::PlantSummary = bridge_runtime::files::read_json(&pj).unwrap();
    assert!(wrong >= 30 && repeated >= 10, "{wrong} wrong, {repeated} repeated");
    // Nothing can be lost on the way in lock-step, so every command is in exactly one bucket: the wrong
    // ones rejected (the handshake-flagged one was counted as lost before), the repeats as
    // duplicates, and the identity of the plant's books holds.
    assert_eq!(p.lost_commands, 0, "{p:?}");
    assert_eq!(p.rejected_commands, wrong, "{p:?}");
    assert_eq!(p.duplicate_commands, repeated, "{p:?}");
    assert_eq!(p.commands_received, seq + repeated, "{p:?}");
    assert!(bridge_runtime::accounting::Accounting::plant_imbalances(&p).is_empty(), "{p:?}");
}

#[test]
fn a_run_outside_the_models_envelope_is_flagged_and_counted_or_stopped_on_request() {
    let dir = scratch("envelope");
    for stop in [false, true] {
        let ns = namespace(&format!("envelope-{stop}"));
        let (plog, clog, pj) =
            (dir.join(format!("p{stop}.log")), dir.join(format!("c{stop}.log")), dir.join(format!("p{stop}.json")));
        let mut args = vec!["run", "--namespace", &ns, "--lockstep", "--duration-s", "0.5", "--amplitude-mm", "1"];
        args.extend(["--summary", pj.to_str().unwrap()]);
        if stop {
            args.push("--stop-outside-envelope");
        }
        let mut plant = spawn("plant", &args, &plog);
        let mut controller =
            spawn("controller", &["run", "--namespace", &ns, "--on-plant-end", "exit", "--mean-torque-nm", "1"], &clog);
        let code = wait(&mut plant, Duration::from_secs(30), &plog);
        assert_eq!(wait(&mut controller, Duration::from_secs(10), &clog), 0);
        let log = std::fs::read_to_string(&plog).unwrap();
        if stop {
            assert_eq!(code, 1, "{log}");
            assert!(log.contains("left its envelope"), "{log}");
            // Its summary is kept, with the error and the ticks until then.
            let p = json(&pj);
            assert!(p["error"].as_str().is_some_and(|e| e.contains("left its envelope")), "{p}");
            assert_eq!(p["envelope_ticks"], 1, "{p}");
        } else {
            assert_eq!(code, 0, "{log}");
            let p = json(&pj);
            assert!(p["envelope_ticks"].as_u64().unwrap() > 0, "{p}");
        }
    }
}

#[test]
fn a_stopped_plant_resumes_at_the_current_tick_instead_of_replaying_the_stall() {
    let dir = scratch("stall");
    let ns = namespace("stall");
    let (plog, clog, pj, cj) =
        (dir.join("plant.log"), dir.join("controller.log"), dir.join("plant.json"), dir.join("controller.json"));
    let args = ["run", "--namespace", &ns, "--rate-hz", "1000", "--duration-s", "3", "--summary", pj.to_str().unwrap()];
    let mut plant = spawn("plant", &args, &plog);
    let cargs = ["run", "--namespace", &ns, "--on-plant-end", "exit", "--summary", cj.to_str().unwrap()];
    let mut controller = spawn("controller", &cargs, &clog);
    node_pid(&ns, "controller");
    std::thread::sleep(Duration::from_millis(1000));
    plant.signal(libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(1000));
    plant.signal(libc::SIGCONT);
    assert_eq!(wait(&mut plant, Duration::from_secs(30), &plog), 0);
    assert_eq!(wait(&mut controller, Duration::from_secs(10), &clog), 0);
    let (p, c) = (json(&pj), json(&cj));
    // The second the plant was stopped is a stall of about 1000 slots, skipped; before, the
    // plant replayed them back to back with past tick times (and missed about 1000 deadlines,
    // which a loaded machine can miss anyway: not asserted).
    assert!(p["stalls"].as_u64().unwrap() >= 1, "{p}");
    assert!(p["stalled_ticks"].as_u64().unwrap() >= 900, "{p}");
    assert_eq!(p["cycles"], 3000, "{p}");
    assert_accounted(&p, &c);
}

#[test]
fn samples_that_repeat_or_carry_an_unknown_flag_land_in_their_own_bucket_at_controller_and_viz() {
    // The test is the plant: among 200 good samples it sends one twice and one with a flag bit
    // no build knows.
    bridge::service::init_logging();
    let dir = scratch("wrong-samples");
    let ns = namespace("wrong-samples");
    let checked = Namespace::new(&ns).unwrap();
    let end = bridge::PlantEnd::open(&checked, WaitMode::Spin).unwrap();
    let (cj, vj, rrd) = (dir.join("controller.json"), dir.join("viz.json"), dir.join("viz.rrd"));
    let cargs = ["run", "--namespace", &ns, "--on-plant-end", "exit", "--summary", cj.to_str().unwrap()];
    let mut controller = spawn("controller", &cargs, &dir.join("c.log"));
    let vargs = ["--namespace", &ns, "--save", rrd.to_str().unwrap(), "--summary", vj.to_str().unwrap()];
    let mut viz = spawn("viz", &[&vargs[..], &["--exit-on-end"]].concat(), &dir.join("v.log"));
    let probe = bridge::service::SubscriberProbe::new(&checked).unwrap();
    let since = Instant::now();
    while probe.sensor_subscribers().unwrap() < 2 {
        assert!(since.elapsed() < Duration::from_secs(60), "controller and viz never subscribed");
        std::thread::sleep(Duration::from_millis(10));
    }
    let hello = bridge::SensorSample { flags: sensor_flags::HANDSHAKE, ..Default::default() };
    'handshake: loop {
        end.publish(&hello).unwrap();
        std::thread::sleep(Duration::from_millis(1));
        while let Some(c) = end.receive_command().unwrap() {
            if c.flags & command_flags::HANDSHAKE != 0 {
                break 'handshake;
            }
        }
    }
    let t0 = bridge::clock::now_ns();
    let mut answers = Vec::new();
    for seq in 0..200u64 {
        let flags = if seq == 100 { 1 << 20 } else { 0 };
        let s = bridge::SensorSample {
            seq,
            tick_time_ns: t0 + seq * 1_000_000,
            sim_time_s: seq as f64 * 1e-3,
            flags,
            ..Default::default()
        };
        end.publish(&s).unwrap();
        if seq == 50 {
            end.publish(&s).unwrap();
        }
        // Each sample answered before the next goes out, so that none is skipped for a newer.
        let since = Instant::now();
        while !answers.iter().any(|a: &Command| a.answers_seq == seq) {
            assert!(since.elapsed() < Duration::from_secs(10), "sample {seq} was never answered");
            while let Some(c) = end.receive_command().unwrap() {
                answers.push(c);
            }
            std::thread::sleep(Duration::from_micros(100));
        }
    }
    let marker = bridge::SensorSample { seq: 200, flags: sensor_flags::END_OF_RUN, ..Default::default() };
    end.publish(&marker).unwrap();
    assert_eq!(wait(&mut controller, Duration::from_secs(10), &dir.join("c.log")), 0);
    assert_eq!(wait(&mut viz, Duration::from_secs(60), &dir.join("v.log")), 0);
    while let Some(c) = end.receive_command().unwrap() {
        answers.push(c);
    }
    let c: bridge::summary::ControllerSummary = bridge_runtime::files::read_json(&cj).unwrap();
    // Before: the repeat counted as a second plant run and was answered twice, and the unknown
    // flag went to the control law.
    assert_eq!((c.samples_received, c.samples_duplicate, c.plant_runs), (201, 1, 1), "{c:?}");
    assert_eq!(c.inputs_rejected, 1, "{c:?}");
    assert_eq!(c.samples_received, c.commands_sent + c.samples_skipped + c.samples_duplicate, "{c:?}");
    assert_eq!(answers.iter().filter(|a| a.answers_seq == 50).count(), 1);
    // The sample with the unknown flag is answered as rejected, unless a newer one was waiting
    // (then it was skipped, and counted so).
    match answers.iter().find(|a| a.answers_seq == 100) {
        Some(a) => assert_ne!(a.flags & command_flags::INPUT_REJECTED, 0, "{a:?}"),
        None => assert!(c.samples_skipped > 0, "sample 100 was neither answered nor skipped: {c:?}"),
    }
    let v: bridge::summary::VizSummary = bridge_runtime::files::read_json(&vj).unwrap();
    assert_eq!((v.samples_duplicate, v.samples_rejected, v.plant_runs), (1, 1, 1), "{v:?}");
    assert_eq!(v.samples_received + v.samples_lost + v.samples_before_join, 201, "{v:?}");
}

#[test]
fn a_controller_notices_a_plant_that_dies_after_it_fell_silent() {
    let dir = scratch("silent-then-dead");
    let ns = namespace("silent-then-dead");
    let (plog, clog, cj) = (dir.join("plant.log"), dir.join("controller.log"), dir.join("controller.json"));
    let mut plant = spawn("plant", &["run", "--namespace", &ns, "--rate-hz", "1000"], &plog);
    let cargs = ["run", "--namespace", &ns, "--on-plant-end", "exit", "--summary", cj.to_str().unwrap()];
    let mut controller = spawn("controller", &cargs, &clog);
    node_pid(&ns, "controller");
    std::thread::sleep(Duration::from_millis(800));
    // Stopped: the controller finds it silent but alive; killed later: it must find it dead.
    // (Before, it asked the registry once per silence and waited for ever.)
    plant.signal(libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(1500));
    plant.signal(libc::SIGKILL);
    plant.wait().unwrap();
    assert_eq!(wait(&mut controller, Duration::from_secs(10), &clog), 0);
    let c = json(&cj);
    assert_eq!(c["plant_losses"], 1, "{c}");
    assert!(std::fs::read_to_string(&clog).unwrap().contains("plant silent"));
}

/// The pid of the alive node `<ns>/<role>`, once it is there.
fn node_pid(ns: &str, role: &str) -> i32 {
    let checked = Namespace::new(ns).unwrap();
    let since = Instant::now();
    loop {
        let nodes = bridge_runtime::registry::list_nodes(&checked).unwrap();
        if let Some(n) = nodes.iter().find(|n| n.name == format!("{ns}/{role}") && n.state == "alive") {
            return n.pid;
        }
        assert!(since.elapsed() < Duration::from_secs(60), "{role} never came up");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn hil_run_stops_cleanly_on_sigterm_and_its_children_die_with_it() {
    // SIGTERM: the run ends early, cleanly, with its summary.
    let dir = scratch("hil-sigterm");
    let ns = namespace("hil-sigterm");
    let log = dir.join("hil.log");
    let args = ["run", "--duration-s", "60", "--viz", "none", "--namespace", &ns, "--out", dir.to_str().unwrap()];
    let mut hil = spawn("hil", &args, &log);
    node_pid(&ns, "plant");
    std::thread::sleep(Duration::from_millis(1500));
    hil.signal(libc::SIGTERM);
    assert_eq!(wait(&mut hil, Duration::from_secs(30), &log), 0, "{}", std::fs::read_to_string(&log).unwrap());
    let s = json(&dir.join("summary.json"));
    assert!(s["cycles"].as_u64().unwrap() < 600_000, "{s}");
    assert_eq!(s["accounting"]["accounted"], true, "{s}");
    // kill -9 of hil: its plant and controller do not spin on without it.
    let ns = namespace("hil-kill");
    let out = dir.join("killed");
    let args = ["run", "--duration-s", "60", "--viz", "none", "--namespace", &ns, "--out", out.to_str().unwrap()];
    let mut hil = spawn("hil", &args, &log);
    let plant = node_pid(&ns, "plant");
    hil.signal(libc::SIGKILL);
    hil.wait().unwrap();
    let since = Instant::now();
    // SAFETY: kill(2) with signal 0 only asks whether the process exists.
    while unsafe { libc::kill(plant, 0) } == 0 {
        assert!(since.elapsed() < Duration::from_secs(10), "the plant {plant} outlived hil");
        std::thread::sleep(Duration::from_millis(20));
    }
}
