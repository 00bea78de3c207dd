//! The paper's experiments through the real processes (lock-step, so the figures are exact and
//! reproducible; they are the model's, not this machine's timing).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use common::*;

fn experiment(args: &[&str], dir: &std::path::Path) -> serde_json::Value {
    let mut all = vec!["experiment"];
    all.extend_from_slice(args);
    all.extend(["--out", dir.to_str().unwrap()]);
    let out = std::process::Command::new(bin("hil")).args(&all).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    json(&dir.join(format!("{}.json", args[0])))
}

#[test]
fn passive_sweep_falls_40_percent_from_5_to_20_hz() {
    let dir = scratch("exp-passive");
    // 5:20:15 is the range 5, 20 (the README's synopsis writes its sweeps so).
    let v = experiment(&["passive", "--freqs", "5:20:15"], &dir);
    let records = v.as_array().unwrap();
    assert_eq!(records.len(), 2, "{v}");
    assert_eq!(
        (records[0]["method"].as_str(), &records[0]["controller_cmd"]),
        (Some("open-circuit"), &serde_json::Value::Null)
    );
    let s = |i: usize| records[i]["apparent_stiffness_rms_kn_per_mm"].as_f64().unwrap();
    let fall = 1.0 - s(1) / s(0);
    assert!((0.35..=0.45).contains(&fall), "{fall}: {v}");
    assert!(records[0]["apparent_stiffness_fundamental_kn_per_mm"].as_f64().unwrap() > 0.0);
}

#[test]
fn active_search_and_adaptive_reproduce_table_4_and_agree() {
    let dir = scratch("exp-active");
    let v = experiment(&["active", "--freqs", "10,20", "--method", "both"], &dir);
    let records = v["records"].as_array().unwrap();
    let find = |f: f64, m: &str| records.iter().find(|r| r["freq_hz"] == f && r["method"] == m).unwrap();
    for (f, paper, tol) in [(10.0, 1.04, 0.10), (20.0, 0.64, 0.20)] {
        for m in ["search", "adaptive"] {
            let r = find(f, m);
            let ta = r["torque_amplitude_nm"].as_f64().unwrap();
            assert!((ta - paper).abs() <= tol * paper, "{f} Hz {m}: {ta}");
            assert!(r["rms_reduction"].as_f64().unwrap() >= 4.0, "{r}");
            assert!(r["loss_free_torque_nm"].as_f64().unwrap() > 1.15);
        }
        assert!(find(f, "adaptive")["fundamental_reduction_db"].as_f64().unwrap() >= 40.0);
    }
    // One comparison per frequency (an empty list used to pass).
    assert_eq!(v["agreement"].as_array().unwrap().len(), 2, "{v}");
    for g in v["agreement"].as_array().unwrap() {
        assert!(g["amplitude_difference_percent"].as_f64().unwrap().abs() <= 3.0, "{g}");
        assert!(g["phase_difference_deg"].as_f64().unwrap().abs() <= 2.0, "{g}");
    }
    // The paper's conclusion: at 20 Hz about half the loss-free active torque.
    let ratio = find(20.0, "adaptive")["torque_over_loss_free"].as_f64().unwrap();
    assert!((0.4..=0.6).contains(&ratio), "{ratio}");
}

#[test]
fn tracking_a_step_from_20_to_18_hz_reconverges_within_2_s() {
    let dir = scratch("exp-track");
    let v = experiment(&["track", "--from-hz", "20", "--to-hz", "18"], &dir);
    let t = v["reconvergence_s"].as_f64().unwrap_or(f64::INFINITY);
    assert!(t <= 2.0, "{v}");
    assert!(v["worst_after_db"].as_f64().unwrap() < 20.0, "the step did disturb the loop: {v}");
    assert!(v["reduction_after_db"].as_f64().unwrap() >= 20.0, "{v}");
    let periods = std::fs::read_to_string(dir.join("track-20-18/periods.csv")).unwrap();
    assert!(periods.starts_with("end_s,freq_hz,force_fundamental_n"));
    assert!(periods.lines().count() > 100);
}
