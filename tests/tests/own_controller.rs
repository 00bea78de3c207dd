//! The user's controller under test: the Rust example on the runner, driven by `hil run` and
//! `hil experiment` through `--controller-cmd`, against the real plant.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::path::PathBuf;

use common::*;

/// The example controller `controller/examples/friction_compensation.rs` (cargo test builds it).
fn example() -> PathBuf {
    let path = bin("hil").parent().unwrap().join("examples").join("friction_compensation");
    assert!(path.is_file(), "{} is not built (cargo test --workspace builds the examples)", path.display());
    path
}

fn hil(args: &[&str]) -> (std::process::Output, String) {
    let out = std::process::Command::new(bin("hil")).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out, text)
}

#[test]
fn the_rust_example_closes_the_loop_at_10_khz_through_hil_run() {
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
}

#[test]
fn a_controller_command_that_writes_no_summary_is_checked_on_the_plants_counts_alone() {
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
