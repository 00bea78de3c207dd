//! `hil replay` (issues #22, #34) with the real processes: a lock-step recording resimulated from
//! its spec gives the same streams (their hashes equal); played back open loop to our controller
//! with the same flags, every answer is as recorded; with another gain, the first answer that
//! differs is the first update of the torque phasor, and the replay exits 1. A real-time run in
//! which the controller fell behind replays as recorded (its skipped samples met as a backlog
//! again); a recording replays with nothing but itself (its files gone, from another folder);
//! a recording of a plant and a controller started by hand replays open loop.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::Duration;

use common::*;
use hil::cmd::replay::ReplayReport;
use hil::recording::Recording;

/// `hil replay REC --out DIR/NAME --json DIR/NAME.json EXTRA`: its exit code, output and report.
fn replay_report(
    rec: &std::path::Path,
    dir: &std::path::Path,
    name: &str,
    extra: &[&str],
) -> (i32, String, ReplayReport) {
    let (out, json) = (dir.join(name), dir.join(format!("{name}.json")));
    let mut args =
        vec!["replay", rec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--json", json.to_str().unwrap()];
    args.extend(extra);
    let (code, text) = hil(&args);
    let report = bridge_runtime::files::read_json(&json).unwrap_or_else(|e| panic!("{e}: {text}"));
    (code, text, report)
}

#[test]
fn a_recording_replays_as_recorded_and_another_gain_diverges_at_the_first_update() {
    let dir = scratch("replay");
    let rec = dir.join("rec.mcap");
    let (code, text) = hil_lockstep("1", &dir.join("run"), &["--record", rec.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let replay = |name: &str, extra: &[&str]| {
        let (out, json, junit) = (dir.join(name), dir.join(format!("{name}.json")), dir.join(format!("{name}.xml")));
        let mut args = vec![
            "replay",
            rec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
            "--junit",
            junit.to_str().unwrap(),
        ];
        args.extend(extra);
        let (code, text) = hil(&args);
        let report: ReplayReport = bridge_runtime::files::read_json(&json).unwrap();
        (code, text, report, std::fs::read_to_string(&junit).unwrap())
    };
    // Resimulated: the same streams, bit for bit.
    let (code, text, r, xml) = replay("resim", &["--mode", "resim"]);
    let s = r.resim.unwrap();
    assert_eq!(code, 0, "{text}");
    assert!(s.sensor_sha256[0] == s.sensor_sha256[1] && s.command_sha256[0] == s.command_sha256[1], "{s:?}");
    assert_eq!(xml.matches("<testcase ").count(), 2, "{xml}");
    // Open loop with the recorded flags: every answer as recorded.
    let (code, text, r, _) = replay("same", &[]);
    let o = r.open_loop.unwrap();
    assert_eq!(
        (code, o.samples, o.compared, o.outside, o.first_divergent_tick),
        (0, 10_000, 10_000, 0, None),
        "{text}"
    );
    // Another gain: the answers agree until the first update of the phasor, where the two gains'
    // steps differ. Before it, the recorded torque is the preload (1 N·m after its 0.1 s ramp).
    let (code, text, r, xml) = replay("gain", &["--controller-flags", "--gain 0.5"]);
    let o = r.open_loop.unwrap();
    let recorded = Recording::read(&rec).unwrap();
    let first_update =
        recorded.commands.iter().map(|c| c.1).find(|c| c.answers_seq > 1000 && c.torque_demand_nm != 1.0);
    assert_eq!(code, 1, "{text}");
    assert_eq!(o.first_divergent_tick, first_update.map(|c| c.answers_seq), "{text}");
    assert!(o.outside > 0 && o.max_abs_diff_nm > 0.0 && xml.contains("<failure"), "{text}");
}

#[test]
fn a_recording_with_faults_and_a_timeline_resimulates_from_its_own_attachments() {
    let dir = scratch("replay-files");
    let (faults, timeline, rec) = (dir.join("stall.toml"), dir.join("step.toml"), dir.join("rec.mcap"));
    let scenario = "seed = 3\n[[stall]]\nat_s = 0.3\nduration_s = 0.2\n\
        [command]\ndrop = 0.05\nstart_s = 0.6\nstop_s = 0.8\n\
        [sensors.load_cell_force_n]\nnoise = 1.0\nstart_s = 0.1\n";
    std::fs::write(&faults, scenario).unwrap();
    std::fs::write(&timeline, "[[change]]\nat_s = 0.5\nfreq_hz = 18.0\n").unwrap();
    let (code, text) = hil_lockstep(
        "1",
        &dir.join("run"),
        &[
            "--faults",
            faults.to_str().unwrap(),
            "--timeline",
            timeline.to_str().unwrap(),
            "--record",
            rec.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{text}");
    // The files are gone: the recording must carry what the re-run needs.
    std::fs::remove_file(&faults).unwrap();
    std::fs::remove_file(&timeline).unwrap();
    let r = Recording::read(&rec).unwrap();
    let kinds: Vec<String> =
        r.events.iter().map(|e| serde_json::to_value(&e.kind).unwrap()["event"].to_string()).collect();
    for kind in ["input_stall_started", "input_stall_ended", "timeline_change"] {
        assert!(kinds.iter().any(|k| k.contains(kind)), "{kind} not in {kinds:?}");
    }
    // Each fault window's opening and closing, at its tick, and every dropped command.
    let at = |kind: &str, fault: &str| {
        let found = r.events.iter().find(|e| {
            let v = serde_json::to_value(&e.kind).unwrap();
            v["event"] == kind && v["fault"] == fault
        });
        found.map(|e| e.tick)
    };
    // The command path's window is in the plant's accumulated simulated time: its edge may
    // fall a tick after 0.6 s.
    let (opened, closed) = (at("fault_started", "command").unwrap(), at("fault_ended", "command").unwrap());
    assert!((6000..=6001).contains(&opened) && (8000..=8001).contains(&closed), "{opened} {closed}");
    let drops: Vec<u64> = r
        .events
        .iter()
        .filter(|e| serde_json::to_value(&e.kind).unwrap()["event"] == "command_dropped")
        .map(|e| e.tick)
        .collect();
    assert!(drops.iter().all(|t| (opened..closed).contains(t)), "{drops:?} outside {opened}..{closed}");
    assert_eq!(at("fault_started", "sensors.load_cell_force_n"), Some(999), "{kinds:?}");
    assert_eq!(at("fault_ended", "sensors.load_cell_force_n"), None, "{kinds:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap()).unwrap();
    let dropped = summary["plant"]["faults"]["command"]["dropped"].as_u64().unwrap();
    assert!(dropped > 50 && drops.len() as u64 == dropped, "{} events, {dropped} dropped", drops.len());
    let (code, text) =
        hil(&["replay", rec.to_str().unwrap(), "--mode", "resim", "--out", dir.join("resim").to_str().unwrap()]);
    assert!(code == 0 && text.contains("samples identical") && text.contains("commands identical"), "{text}");
    // Open loop, from another folder (its default runs/ there): the files are not read again.
    let elsewhere = scratch("replay-files-elsewhere");
    let (code, text) = hil_in(&elsewhere, &["replay", rec.to_str().unwrap()]);
    assert!(code == 0 && text.contains(" 0 outside"), "{text}");
    assert!(elsewhere.join("runs").is_dir(), "{text}");
}

#[test]
fn a_real_time_run_whose_controller_fell_behind_replays_as_recorded() {
    let _turn = one_at_a_time();
    let dir = scratch("replay-behind");
    let (ns, rec, run) = (namespace("replay-behind"), dir.join("rt.mcap"), dir.join("run"));
    let args = ["run", "--rate-hz", "2000", "--duration-s", "4", "--wait", "block", "--viz", "none"];
    let more = ["--namespace", &ns, "--out", run.to_str().unwrap(), "--record", rec.to_str().unwrap()];
    let log = dir.join("hil.log");
    let mut hil_run = spawn("hil", &[&args[..], &more].concat(), &log);
    wait_for_text(&run.join("plant.log"), ": running", 0, Duration::from_secs(30));
    // Stopped twice for 30 ms mid-run: a page fault, a GC pause, a busy host.
    let controller = pid_of("controller", &ns, Duration::from_secs(5));
    for _ in 0..2 {
        std::thread::sleep(Duration::from_millis(1000));
        unsafe { libc::kill(controller, libc::SIGSTOP) };
        std::thread::sleep(Duration::from_millis(30));
        unsafe { libc::kill(controller, libc::SIGCONT) };
    }
    let code = wait(&mut hil_run, Duration::from_secs(60), &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(code, 0, "{text}");
    let skipped = json(&run.join("controller.json"))["samples_skipped"].as_u64().unwrap();
    assert!(skipped > 0, "the controller skipped nothing: {text}");
    // The same controller and flags: every answer as recorded, every skip skipped again.
    let (code, text, r) = replay_report(&rec, &dir, "same", &[]);
    let o = r.open_loop.unwrap();
    assert_eq!((code, o.outside, o.skips_differing, o.first_divergent_tick), (0, 0, 0, None), "{text}");
    assert!(o.skipped_as_recorded > 0 && o.replayed_samples_skipped == Some(o.skipped_as_recorded), "{text}");
    // The run's skips are those the replay met as a backlog, lost (beyond the buffer), or among
    // the last samples (after the last answer: the recording cannot tell).
    let after = o.undetermined.after_last_answer;
    let met = o.skipped_as_recorded + o.lost_as_recorded;
    assert!((met..=met + after).contains(&skipped), "{skipped} skipped in the run: {text}");
    assert_eq!(o.undetermined.total(), after, "{text}");
    // Another gain still diverges, at a tick named.
    let (code, text, r) = replay_report(&rec, &dir, "gain", &["--controller-flags", "--gain 0.3"]);
    let o = r.open_loop.unwrap();
    assert!(code == 1 && o.outside > 0 && o.first_divergent_tick.is_some(), "{text}");
    assert!(text.contains("first divergent tick"), "{text}");
}

#[test]
fn a_recording_made_by_hand_replays_open_loop_and_resim_says_it_needs_a_spec() {
    let _turn = one_at_a_time();
    let dir = scratch("replay-by-hand");
    let (ns, rec) = (namespace("replay-by-hand"), dir.join("F.mcap"));
    let (plog, clog) = (dir.join("plant.log"), dir.join("controller.log"));
    // As the README starts them by hand, our adaptive controller (hil run's default law).
    let mut controller =
        spawn("controller", &["run", "--namespace", &ns, "--wait", "block", "--mode", "adaptive"], &clog);
    let args = ["run", "--namespace", &ns, "--lockstep", "--duration-s", "1", "--record", rec.to_str().unwrap()];
    let mut plant = spawn("plant", &args, &plog);
    assert_eq!(wait(&mut plant, Duration::from_secs(60), &plog), 0, "{}", std::fs::read_to_string(&plog).unwrap());
    controller.terminate(); // it waits for the plant's next run, as started by hand
    wait(&mut controller, Duration::from_secs(10), &clog);
    let (code, text, r) = replay_report(&rec, &dir, "open", &[]);
    let o = r.open_loop.unwrap();
    assert_eq!((code, o.compared, o.outside), (0, 10_000, 0), "{text}");
    assert!(text.contains("plant run recording"), "{text}");
    // Another law than the one recorded diverges from the first answer.
    let (code, text, r) = replay_report(&rec, &dir, "passive", &["--controller-flags", "--mode passive"]);
    assert!(code == 1 && r.open_loop.unwrap().first_divergent_tick.is_some(), "{text}");
    let (code, text) = hil(&["replay", rec.to_str().unwrap(), "--mode", "resim"]);
    assert!(code == 2 && text.contains("hil run spec"), "{text}");
}
