//! The user's controller under test, driven by `hil run` and `hil experiment` through
//! `--controller-cmd` against the real plant: the Rust example on the runner, and the Python
//! example on the Python package (installed into a venv under target/tmp the first time).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::*;

/// The example controller `controller/examples/friction_compensation.rs` (cargo test builds it).
fn example() -> PathBuf {
    let path = bin("hil").parent().unwrap().join("examples").join("friction_compensation");
    assert!(path.is_file(), "{} is not built (cargo test --workspace builds the examples)", path.display());
    path
}

fn hil(args: &[&str]) -> (std::process::Output, String) {
    let out = Command::new(bin("hil")).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out, text)
}

#[test]
fn the_rust_example_closes_the_loop_at_10_khz_through_hil_run() {
    let _turn = one_at_a_time();
    let dir = scratch("own-run");
    let cmd = example().display().to_string();
    let (out, text) =
        hil(&["run", "--duration-s", "1", "--viz", "none", "--controller-cmd", &cmd, "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("all accounted"), "{text}");
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["rate_hz"], 10_000.0);
    assert_eq!(s["cycles"], 10_000);
    assert_eq!(s["controller_cmd"], cmd.as_str());
    assert_eq!(s["controller"]["mode"], "friction-compensation", "{s}");
    assert_eq!(s["accounting"]["accounted"], true, "{s}");
    assert_accounted(&s["plant"], &s["controller"]);
    // The runner wrote its histograms into the run folder it was given.
    assert!(dir.join("controller_compute.hgrm").is_file());
}

#[test]
fn hil_experiment_reports_the_reduction_of_the_users_controller_beside_the_search() {
    let _turn = one_at_a_time();
    let dir = scratch("own-active");
    let cmd = example().display().to_string();
    let (out, text) =
        hil(&["experiment", "active", "--freqs", "20", "--controller-cmd", &cmd, "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{text}");
    let v = json(&dir.join("active.json"));
    let records = v["records"].as_array().unwrap();
    let by = |m: &str| records.iter().find(|r| r["method"] == m).unwrap_or_else(|| panic!("no {m} record: {v}"));
    let (search, ours) = (by("search"), by("controller-cmd"));
    // Cancelling the motor's viscous friction helps, but is no match for the searched sine.
    let reduction = ours["rms_reduction"].as_f64().unwrap();
    assert!((1.5..4.0).contains(&reduction), "{ours}");
    assert!(search["rms_reduction"].as_f64().unwrap() > 2.0 * reduction, "{search}");
    assert_eq!(v["agreement"].as_array().unwrap().len(), 1, "{v}");
    // Every record and line says which controller drove it: the user's is never labelled ours.
    assert_eq!(ours["controller_cmd"], cmd.as_str(), "{ours}");
    assert!(search["controller_cmd"].is_null(), "the search is our sine: {search}");
    assert_eq!(v["agreement"][0]["method"], "controller-cmd", "{v}");
    assert!(text.contains("controller-cmd vs search") && !text.contains("adaptive vs search"), "{text}");
    assert!(
        text.contains(&format!("controller under test: `{cmd}` (its records: method \"controller-cmd\")")),
        "{text}"
    );
}

#[test]
fn hil_experiment_passive_with_the_users_controller_says_so_in_its_records_and_printout() {
    let _turn = one_at_a_time();
    let dir = scratch("own-passive");
    let cmd = example().display().to_string();
    let (out, text) =
        hil(&["experiment", "passive", "--freqs", "20", "--controller-cmd", &cmd, "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{text}");
    let v = json(&dir.join("passive.json"));
    let r = &v.as_array().unwrap()[0];
    assert_eq!(
        (r["method"].as_str(), r["controller_cmd"].as_str()),
        (Some("controller-cmd"), Some(cmd.as_str())),
        "{v}"
    );
    assert!(!text.contains("motor open circuit") && text.contains(&format!("`{cmd}`")), "{text}");
}

#[test]
fn a_controller_command_that_writes_no_summary_is_checked_on_the_plants_counts_alone() {
    let _turn = one_at_a_time();
    let dir = scratch("own-nosummary");
    // The example with its summary path taken away: the run is still checked, plant side only.
    let cmd = format!("env -u HIL_CONTROLLER_SUMMARY {}", example().display());
    let (out, text) =
        hil(&["run", "--duration-s", "0.5", "--viz", "none", "--controller-cmd", &cmd, "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("the controller wrote no summary"), "{text}");
    let s = json(&dir.join("summary.json"));
    assert!(s["controller"].is_null(), "{s}");
    assert_eq!(s["accounting"]["accounted"], true, "{s}");
    assert!(s["accounting"]["commands_received"].as_u64().unwrap() > 0, "{s}");
}

#[test]
fn hil_chaos_takes_the_users_controller_and_restarts_it_after_its_faults() {
    let _turn = one_at_a_time();
    let dir = scratch("chaos-cmd");
    let cmd = example().display().to_string();
    let json_path = dir.join("chaos.json");
    let out = dir.join("rounds");
    let ns = namespace("chaos-cmd");
    // Seed 20 deals a restart and a kill -9 of the controller, then a kill -9 of the plant.
    let args = ["chaos", "--rounds", "3", "--seed", "20", "--round-s", "1", "--namespace", &ns];
    let (o, text) = hil(&[
        &args[..],
        &["--out", out.to_str().unwrap(), "--json", json_path.to_str().unwrap()],
        &["--controller-cmd", &cmd],
    ]
    .concat());
    assert!(o.status.success(), "{text}");
    let r = json(&json_path);
    assert_eq!(r["controller_cmd"], cmd.as_str(), "{r}");
    assert_eq!(r["invariants_held"], true, "{r}");
    let faults: Vec<&str> =
        r["round_reports"].as_array().unwrap().iter().map(|x| x["fault"].as_str().unwrap()).collect();
    assert_eq!(faults, ["restart_controller", "kill9_controller", "kill9_plant"]);
}

/// The Python example through `hil run` at 1 kHz (real time, or lock-step), checked: every
/// sample and command accounted, no command lost or rejected, and in lock-step no sample lost
/// (in real time a Python process descheduled for longer than its buffer loses samples, which
/// the accounting counts). Returns how many samples the zero-order hold was checked on, bit for
/// bit (sample k carries the torque of the command answering sample k-1 wherever that command
/// was applied as sent: no miss, safe state or limit).
fn python_run(test: &str, lockstep: bool, extra: &[&str]) -> usize {
    let dir = scratch(test);
    let record = dir.join("record.csv");
    let example = repo().join("controller/python/examples/sine_controller.py");
    let cmd = format!("{} {} --record {}", python().display(), example.display(), record.display());
    let args = ["run", "--rate-hz", "1000", "--duration-s", "2", "--viz", "none", "--out", dir.to_str().unwrap()];
    let mut all = args.to_vec();
    all.extend(["--controller-cmd", &cmd]);
    if lockstep {
        all.push("--lockstep");
    }
    all.extend(extra);
    let (out, text) = hil(&all);
    assert!(out.status.success(), "{text}");
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["cycles"], 2000, "{s}");
    assert_eq!(s["accounting"]["accounted"], true, "{s}");
    assert_accounted(&s["plant"], &s["controller"]);
    assert_eq!(s["plant"]["lost_commands"], 0, "{s}");
    assert_eq!(s["plant"]["rejected_commands"], 0, "{s}");
    if lockstep {
        assert_eq!(s["controller"]["samples_lost"], 0, "{s}");
    }
    let (checked, answered) = zero_order_hold(&std::fs::read_to_string(&record).unwrap());
    // The record holds exactly the samples the controller answered: one command each.
    assert_eq!(Some(answered as u64), s["controller"]["commands_sent"].as_u64(), "{s}");
    checked
}

/// Checks the hold on every sample of a record file; returns how many were checked, and how many
/// samples were answered (recorded with their command).
fn zero_order_hold(text: &str) -> (usize, usize) {
    let mut demands = std::collections::HashMap::new();
    let mut samples = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split(',').collect();
        match f[..] {
            ["S", seq, applied, flags] => samples.push((
                seq.parse::<u64>().unwrap(),
                applied.parse::<f64>().unwrap(),
                flags.parse::<u32>().unwrap(),
            )),
            [seq, demand] => {
                demands.insert(seq.parse::<u64>().unwrap(), demand.parse::<f64>().unwrap());
            }
            _ => panic!("bad record line {line:?}"),
        }
    }
    let held = bridge::sensor_flags::COMMAND_MISSING
        | bridge::sensor_flags::SAFE_STATE
        | bridge::sensor_flags::PEAK_LIMIT
        | bridge::sensor_flags::CONTINUOUS_LIMIT;
    let checked: Vec<_> = samples.iter().filter(|(k, _, flags)| *k > 0 && flags & held == 0).collect();
    for (k, applied, _) in &checked {
        let demand = demands.get(&(k - 1)).unwrap_or_else(|| panic!("no command recorded for sample {}", k - 1));
        assert_eq!(applied.to_bits(), demand.to_bits(), "sample {k}: applied {applied}, commanded {demand}");
    }
    assert_eq!(samples.len(), demands.len(), "each answered sample is recorded with its command");
    (checked.len(), samples.len())
}

#[test]
fn the_python_example_closes_the_loop_at_1_khz_with_every_command_accounted() {
    let _turn = one_at_a_time();
    // In real time, how many samples a Python loop answers on time depends on how busy the
    // machine is (it answers the newest and skips the others, counted): the hold is checked on
    // every one that was applied, and the accounting on all of them. None checked would make
    // the check empty: it would mean no command of 2000 ticks came on time.
    let checked = python_run("own-python", false, &[]);
    assert!(checked > 0, "no sample's hold was checked");
}

#[test]
fn the_python_example_keeps_the_zero_order_hold_exact_in_lock_step() {
    let _turn = one_at_a_time();
    // In lock-step every command is applied: the hold is checked on (nearly) every sample.
    let checked = python_run("own-python-lockstep", true, &[]);
    assert!(checked >= 1900, "{checked} of 2000 samples checked");
}

#[test]
fn the_python_example_serves_a_relayed_run_from_its_own_domain() {
    let _turn = one_at_a_time();
    // The package reads HIL_DOMAIN: hil puts it in the controller's domain, and the relays carry
    // the loop (their accounting is part of the run's, checked in python_run).
    let checked = python_run("own-python-relayed", true, &["--transport", "zenoh", "--wait", "block"]);
    assert!(checked >= 1900, "{checked} of 2000 samples checked");
}

#[test]
fn a_real_time_python_run_that_fell_behind_replays_with_the_same_skips() {
    let _turn = one_at_a_time();
    let dir = scratch("own-python-replay");
    let (rec, run, log) = (dir.join("rt.mcap"), dir.join("run"), dir.join("hil.log"));
    let example = repo().join("controller/python/examples/sine_controller.py");
    let cmd = format!("{} {}", python().display(), example.display());
    let (run_dir, rec_file) = (run.to_str().unwrap(), rec.to_str().unwrap());
    let args = ["run", "--rate-hz", "1000", "--duration-s", "3", "--viz", "none", "--out", run_dir];
    let mut hil_run = spawn("hil", &[&args[..], &["--record", rec_file, "--controller-cmd", &cmd]].concat(), &log);
    wait_for_text(&run.join("plant.log"), ": running", 0, std::time::Duration::from_secs(60));
    // Stopped for 40 ms mid-run: it meets a backlog when it wakes, and skips it.
    let python = pid_of("python", example.to_str().unwrap(), std::time::Duration::from_secs(5));
    std::thread::sleep(std::time::Duration::from_millis(1000));
    unsafe { libc::kill(python, libc::SIGSTOP) };
    std::thread::sleep(std::time::Duration::from_millis(40));
    unsafe { libc::kill(python, libc::SIGCONT) };
    let code = wait(&mut hil_run, std::time::Duration::from_secs(60), &log);
    assert_eq!(code, 0, "{}", std::fs::read_to_string(&log).unwrap());
    // Replayed to the recorded command: the Python runner holds each backlog sample and answers
    // the one behind it, as in the run.
    let json_file = dir.join("replay.json");
    let (out, text) = hil(&[
        "replay",
        rec_file,
        "--out",
        dir.join("replay").to_str().unwrap(),
        "--json",
        json_file.to_str().unwrap(),
    ]);
    let r: hil::cmd::replay::ReplayReport = bridge_runtime::files::read_json(&json_file).unwrap();
    let o = r.open_loop.unwrap();
    assert!(out.status.success() && o.outside == 0 && o.skips_differing == 0, "{text}");
    assert!(o.skipped_as_recorded > 0 && o.replayed_samples_skipped == Some(o.skipped_as_recorded), "{text}");
}
