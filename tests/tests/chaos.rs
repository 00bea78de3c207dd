//! `hil chaos` in short: every fault once, against the real processes, every invariant held.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::Duration;

use common::*;

#[test]
fn every_fault_once_and_every_invariant_held() {
    let _turn = one_at_a_time();
    let dir = scratch("chaos");
    let (out, json_path, log) = (dir.join("rounds"), dir.join("chaos.json"), dir.join("hil.log"));
    let args = [
        "chaos",
        "--rounds",
        "11",
        "--seed",
        "3",
        "--round-s",
        "1",
        "--namespace",
        &namespace("chaos"),
        "--out",
        out.to_str().unwrap(),
        "--json",
        json_path.to_str().unwrap(),
    ];
    let mut hil = spawn("hil", &args, &log);
    let code = wait(&mut hil, Duration::from_secs(300), &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(code, 0, "{text}");
    let r = json(&json_path);
    assert_eq!(r["rounds"], 11, "{r}");
    assert_eq!(r["invariants_held"], true, "{r}");
    assert_eq!(r["failures"].as_array().unwrap().len(), 0, "{r}");
    let faults = r["faults"].as_object().unwrap();
    assert_eq!(faults.len(), 11, "{r}");
    assert!(faults.values().all(|n| n == 1), "{r}");
    // The watcher saw every round's samples (the rounds ran, the checks had something to check).
    for round in r["round_reports"].as_array().unwrap() {
        assert!(round["samples_watched"].as_u64().unwrap() >= 1000, "{round}");
    }
    assert!(text.contains("all held"), "{text}");
}

/// Across hosts, each relay's fault once (short rounds at 1 kHz, blocking waits: five processes
/// on a small machine), every invariant held, each kind in the report.
#[test]
fn the_relays_faults_across_hosts_each_once_and_every_invariant_held() {
    // Not beside the other chaos test: its loop spins on both cores and times a controller's
    // death, which five relayed processes beside it delayed past its watchdog.
    let _turn = one_at_a_time();
    let dir = scratch("chaos-zenoh");
    let (out, json_path, log) = (dir.join("rounds"), dir.join("chaos.json"), dir.join("hil.log"));
    let kinds =
        ["kill9_relay_plant_side", "kill9_relay_controller_side", "sigstop_relay", "link_cut", "intruder_relay"];
    let only = kinds.join(",");
    let ns = namespace("chaos-zenoh");
    let args = ["chaos", "--transport", "zenoh", "--only", &only, "--rounds", "5", "--seed", "5", "--rate-hz", "1000"];
    let files = ["--wait", "block", "--namespace", &ns, "--out", out.to_str().unwrap()];
    let mut hil = spawn("hil", &[&args[..], &files, &["--json", json_path.to_str().unwrap()]].concat(), &log);
    let code = wait(&mut hil, Duration::from_secs(300), &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(code, 0, "{text}");
    let r = json(&json_path);
    assert_eq!((r["transport"].as_str(), r["invariants_held"].as_bool()), (Some("zenoh"), Some(true)), "{r}");
    let faults = r["faults"].as_object().unwrap();
    let mut sorted = kinds.to_vec();
    sorted.sort_unstable();
    assert_eq!(faults.keys().map(String::as_str).collect::<Vec<_>>(), sorted, "{r}");
    for round in r["round_reports"].as_array().unwrap() {
        assert!(round["samples_watched"].as_u64().unwrap() >= 500, "{round}");
        // Both relays' summaries (a killed one's replacement in its place), each named by side.
        let sides: Vec<&str> = round["relays"].as_array().unwrap().iter().filter_map(|s| s["side"].as_str()).collect();
        assert!(sides.contains(&"plant") && sides.contains(&"controller"), "{round}");
        if round["fault"] == "link_cut" {
            // Root here (CI, the development machine): a veth pair cut, never a skip.
            assert_eq!(round["cut_with"], "veth", "{round}");
        }
        if round["fault"] != "intruder_relay" {
            assert!(round["outage_s"].as_f64().unwrap() > 0.0, "the link's fault broke the loop: {round}");
        }
    }
}
