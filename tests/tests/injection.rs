//! Faults the plant injects (issue #12): seeded and deterministic in lock-step, counted apart
//! from the transport, and the timing margin `hil margin` finds where the update law puts it.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::path::Path;
use std::process::Command;

use common::*;

/// The tests take turns. Each run's plant and controller spin: two runs side by side are four
/// spinning processes on a small machine's two cores, where a lock-step handoff waits for a
/// scheduler slice (about 150 steps/s: a 2 s run outlasts hil's budget) and a real-time loop
/// misses every deadline.
static MACHINE: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn alone() -> std::sync::MutexGuard<'static, ()> {
    MACHINE.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A lock-step `hil run` of `duration_s` at 10 kHz with the scenario `toml`: its summary.
fn run_with(dir: &Path, name: &str, toml: &str, duration_s: &str, extra: &[&str]) -> serde_json::Value {
    let scenario = dir.join(format!("{name}.toml"));
    std::fs::write(&scenario, toml).unwrap();
    let out = dir.join(name);
    let mut args = vec!["run", "--lockstep", "--viz", "none", "--duration-s", duration_s];
    args.extend(["--faults", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    args.extend(extra);
    let (code, text) = hil(&args);
    assert_eq!(code, 0, "{text}");
    json(&out.join("summary.json"))
}

const SCENARIO: &str = "seed = 5\n[command]\ndelay_ms = 2.0\njitter_ms = 0.5\ndrop = 0.02\nduplicate = 0.01\n\
                        reorder = 0.01\n[sensors.load_cell_force_n]\nnoise = 20.0\nquantisation_bits = 12\n";

#[test]
fn a_seeded_scenario_gives_the_same_bits_twice_and_another_seed_other_bits() {
    let _alone = alone();
    let dir = scratch("inject-seed");
    let a = run_with(&dir, "a", SCENARIO, "1", &[]);
    let b = run_with(&dir, "b", SCENARIO, "1", &[]);
    let c = run_with(&dir, "c", &SCENARIO.replace("seed = 5", "seed = 6"), "1", &[]);
    let digest = |s: &serde_json::Value| s["plant"]["channels_digest"].as_str().unwrap().to_string();
    assert_eq!(digest(&a), digest(&b), "one scenario, one seed: the same run");
    assert_ne!(digest(&a), digest(&c), "another seed: other faults");
    // hil run checks the cross-process run against the same code (faults and all) in one process.
    for s in [&a, &b, &c] {
        assert_eq!(s["lockstep_identical"], true, "{s}");
        assert_eq!(s["accounting"]["accounted"], true);
        let f = &s["plant"]["faults"]["command"];
        assert!(f["dropped"].as_u64().unwrap() > 0 && f["reordered"].as_u64().unwrap() > 0, "{f}");
        let counts: bridge::summary::CommandFaultCounts = serde_json::from_value(f.clone()).unwrap();
        assert!(counts.balanced(), "{f}");
    }
    assert_ne!(a["plant"]["faults"]["command"], c["plant"]["faults"]["command"]);
}

#[test]
fn one_percent_drops_over_1e5_commands_are_the_injections_not_the_transports() {
    let _alone = alone();
    let dir = scratch("inject-drop");
    let s = run_with(&dir, "drop", "seed = 11\n[command]\ndrop = 0.01\n", "10", &["--rate-hz", "10000"]);
    let p = &s["plant"];
    let f = &p["faults"]["command"];
    let entered = f["entered"].as_u64().unwrap() as f64;
    assert!(entered >= 99_990.0, "{f}");
    let (expected, sigma) = (0.01 * entered, (entered * 0.01 * 0.99).sqrt());
    let dropped = f["dropped"].as_u64().unwrap() as f64;
    assert!((dropped - expected).abs() <= 3.0 * sigma, "{dropped} dropped, {expected} ± {sigma} expected");
    assert_eq!(f["empty_ticks"].as_u64().unwrap() as f64, dropped, "each drop leaves its tick without a command");
    // The bridge lost nothing and missed nothing: the drops are the injection's.
    assert_eq!(p["lost_commands"], 0);
    assert_eq!(p["deadline_misses"], 0);
    assert_eq!(s["lost_samples"], 0);
    assert_eq!(s["accounting"]["accounted"], true);
}

#[test]
fn a_faulty_load_cell_misleads_the_controller_and_an_input_stall_is_withheld_not_lost() {
    let _alone = alone();
    let dir = scratch("inject-sensor");
    // A load cell stuck at 0 N from the start: the controller sees no force and never acts.
    let stuck = run_with(&dir, "stuck", "[sensors.load_cell_force_n]\nstuck_at = 0.0\n", "3", &[]);
    let clean = run_with(&dir, "clean", "seed = 1\n", "3", &[]);
    let reduction = |s: &serde_json::Value| s["force"]["fundamental_reduction"].as_f64().unwrap();
    assert!(reduction(&clean) > 100.0 && reduction(&stuck) < 10.0, "{} vs {}", reduction(&clean), reduction(&stuck));
    assert_eq!(stuck["plant"]["faults"]["sensors"][0]["stuck"], stuck["cycles"]);
    // 0.2 s with no sample reaching the controller, in lock-step: 2000 samples withheld, each a
    // missed deadline (so the plant goes to its safe torque), none lost by the bridge.
    let stalled = run_with(&dir, "stall", "[[stall]]\nat_s = 1.0\nduration_s = 0.2\n", "2", &[]);
    let p = &stalled["plant"];
    let withheld = p["samples_withheld"].as_u64().unwrap();
    assert!((1999..=2001).contains(&withheld), "{withheld}");
    assert_eq!(p["deadline_misses"].as_u64().unwrap(), withheld);
    assert_eq!(p["outages"], 1);
    assert_eq!(stalled["accounting"]["samples_lost"], 0);
    assert_eq!(stalled["accounting"]["samples_withheld"].as_u64().unwrap(), withheld);
    assert_eq!(stalled["accounting"]["accounted"], true, "{}", stalled["accounting"]);
    // The stall and the safe state it leads to are in the in-process reference too.
    assert_eq!(stalled["lockstep_identical"], true, "compared bit for bit, the stall included");
}

#[test]
fn a_misspelt_key_or_a_bad_value_exits_2_naming_it() {
    let _alone = alone();
    let dir = scratch("inject-bad");
    let bad = dir.join("bad.toml");
    for (text, named) in [
        ("[command]\ndelay_ms = 2\ndorp = 0.01\n", "dorp"),
        ("[command]\ndrop = 2\n", "command.drop"),
        ("[sensors.load_cel_force_n]\nnoise = 1\n", "load_cel_force_n"),
        ("[sensors.motor_speed_rad_per_s]\nquantisation_bits = 8\n", "quantisation_range"),
        ("[command]\ndelay_ticks = 1000000000000\n", "delay_ticks"),
    ] {
        std::fs::write(&bad, text).unwrap();
        for bin_args in [
            vec!["plant", "run", "--duration-s", "1", "--faults", bad.to_str().unwrap()],
            vec!["hil", "run", "--duration-s", "1", "--viz", "none", "--faults", bad.to_str().unwrap()],
        ] {
            let out = Command::new(bin(bin_args[0])).args(&bin_args[1..]).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{bin_args:?}: {err}");
            assert!(err.contains(named) && err.trim().lines().count() == 1, "{bin_args:?}: {err}");
        }
    }
}

#[test]
fn hil_margin_finds_the_delay_margin_the_update_law_predicts_at_two_frequencies() {
    let _alone = alone();
    let dir = scratch("inject-margin");
    for (freq, delays) in [("20", "6,7,8,9,10"), ("10", "17,18,19,20,21")] {
        let json_path = dir.join(format!("margin-{freq}.json"));
        let out = dir.join(format!("m{freq}"));
        let (code, text) = hil(&[
            "margin",
            "--delay-ms",
            delays,
            "--freq-hz",
            freq,
            "--identification",
            "0",
            "--rate-hz",
            "2000",
            "--out",
            out.to_str().unwrap(),
            "--json",
            json_path.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{text}");
        let r = json(&json_path);
        let predicted = r["theory"]["margin_ms"].as_f64().unwrap();
        let margin = r["margin"].as_f64().unwrap_or_else(|| panic!("{text}"));
        // Within one step of the sweep: the last value that converges is below the prediction,
        // the first that does not is above it.
        assert!(
            margin < predicted && predicted < margin + 1.0,
            "{freq} Hz: margin {margin}, predicted {predicted}\n{text}"
        );
        assert_eq!(r["margin_beyond_sweep"], false);
        let points = r["points"].as_array().unwrap();
        assert!(points[0]["converged"] == true && points[0]["converge_s"].as_f64().is_some());
        assert!(points.last().unwrap()["converge_s"].is_null());
    }
}

#[test]
fn on_the_clock_an_added_200_us_is_two_ticks_at_10_khz_kept_apart_from_the_round_trip() {
    let _alone = alone();
    let dir = scratch("inject-realtime");
    let scenario = dir.join("rt.toml");
    std::fs::write(&scenario, "[command]\ndelay_ms = 0.2\n").unwrap();
    let out = dir.join("run");
    let (code, text) = hil(&[
        "run",
        "--duration-s",
        "1",
        "--viz",
        "none",
        "--faults",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    let s = json(&out.join("summary.json"));
    let f = &s["plant"]["faults"]["command"];
    assert_eq!(f["delay_ticks"], 2, "{f}");
    assert!(f["entered"].as_u64().unwrap() > 0, "no command came on time: {}", s["plant"]);
    let injected = &s["latency_ns"]["injected_delay"];
    // Every command that entered was delayed by exactly two periods (within the histogram's
    // 3 significant digits); the round trip holds the transport's arrivals, nothing injected.
    assert_eq!(injected["count"], f["entered"]);
    let (min, max) = (injected["min"].as_u64().unwrap(), injected["max"].as_u64().unwrap());
    assert!((199_000..=201_000).contains(&min) && (199_000..=201_000).contains(&max), "{injected}");
    assert_eq!(s["latency_ns"]["round_trip"]["count"], s["plant"]["commands_received"]);
    assert_eq!(s["accounting"]["accounted"], true);
}

#[test]
fn jitter_drawn_from_a_recorded_hgrm_follows_its_distribution() {
    let _alone = alone();
    let dir = scratch("inject-hgrm");
    // A "network" whose latency is uniform from 1 to 2 ms, as an HdrHistogram percentile file.
    let mut h = bridge_runtime::latency::LatencyHistogram::new();
    for us in 1000..=2000u64 {
        h.record(us * 1000);
    }
    h.write_hgrm(&dir.join("net.hgrm")).unwrap();
    let s = run_with(&dir, "hgrm", "seed = 2\n[command]\njitter_hgrm = \"net.hgrm\"\n", "1", &[]);
    assert_eq!(s["lockstep_identical"], true, "{s}");
    let d = &s["latency_ns"]["injected_delay"];
    let (min, p50, max) = (d["min"].as_u64().unwrap(), d["p50"].as_u64().unwrap(), d["max"].as_u64().unwrap());
    // Whole ticks of 0.1 ms, nearest to the draw.
    assert!(min >= 990_000 && max <= 2_010_000, "{d}");
    assert!((1_400_000..=1_600_000).contains(&p50), "{d}");
}
