//! `hil chaos` in short: every fault once, against the real processes, every invariant held.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::Duration;

use common::*;

#[test]
fn every_fault_once_and_every_invariant_held() {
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
