//! `hil stress` produces its table and report (figures are reported, never asserted).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use common::*;
use hil::recording::Recording;

#[test]
fn a_short_stress_run_produces_its_table_with_baselines() {
    let dir = scratch("stress");
    let out = std::process::Command::new(bin("hil"))
        .args(["stress", "--rates", "1000,10000", "--duration-s", "0.3", "--baseline", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    for needle in ["rate_hz", "miss_rate", "p99.99_us", "bridge/iceoryx2", "bridge/raw", "lock-step"] {
        assert!(stdout.contains(needle), "{needle} not in\n{stdout}");
    }
    let r = json(&dir.join("stress.json"));
    let rows = r["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6, "{r}");
    for (row, (rate, transport)) in rows.iter().zip([
        (1000.0, "bridge"),
        (1000.0, "iceoryx2"),
        (1000.0, "raw"),
        (10000.0, "bridge"),
        (10000.0, "iceoryx2"),
        (10000.0, "raw"),
    ]) {
        assert_eq!(row["rate_hz"], rate);
        assert_eq!(row["transport"], transport);
        let cycles = row["cycles"].as_u64().unwrap();
        assert_eq!(cycles, (0.3 * rate) as u64, "{row}");
        assert!(row["round_trip"]["count"].as_u64().unwrap() > 0, "{row}");
        // A bridge row is its run's plant summary: its misses are the plant's deadline misses
        // and the tick slots its stalls skipped, its round trips the plant's.
        if transport == "bridge" {
            let p = json(&dir.join(format!("bridge-{}-0", rate as u64)).join("plant.json"));
            let (misses, stalled) = (p["deadline_misses"].as_u64().unwrap(), p["stalled_ticks"].as_u64().unwrap());
            assert_eq!(row["misses"].as_u64(), Some(misses + stalled), "{row}\n{p}");
            assert_eq!(row["stalled_ticks"].as_u64(), Some(stalled), "{row}");
            assert_eq!(row["cycles"], p["cycles"], "{row}");
            assert_eq!(row["round_trip"], p["latency_ns"]["round_trip"], "{row}");
        }
    }
    assert_eq!(r["ratios"].as_array().unwrap().len(), 2);
    // Lock-step against its ceiling, a bare iceoryx2 back-to-back ping-pong in the same run.
    let (steps, ceiling) = (r["lockstep_steps_per_s"].as_f64().unwrap(), r["lockstep_ceiling_per_s"].as_f64().unwrap());
    assert!(steps > 0.0 && ceiling > 0.0, "{r}");
    assert!((r["lockstep_over_ceiling"].as_f64().unwrap() - steps / ceiling).abs() < 1e-9);
    assert!(stdout.contains("back-to-back ping-pong"), "{stdout}");
    assert!(r["machine"]["cpus"].as_u64().unwrap() >= 1);
}

#[test]
fn viz_windows_alternate_in_one_run_and_every_tick_lands_in_one_arm() {
    let dir = scratch("stress-viz");
    let out = std::process::Command::new(bin("hil"))
        .args(["stress", "--rates", "1000", "--duration-s", "0.3", "--viz", "--viz-windows", "4"])
        .args(["--viz-window-s", "2", "--viz-cpu", "0", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("on / off") && stdout.contains("noise floor"), "{stdout}");
    let r = json(&dir.join("stress.json"));
    let v = &r["viz_effect"][0];
    assert_eq!(v["rate_hz"], 1000.0, "{v}");
    assert_eq!((v["windows_off"].as_u64(), v["windows_on"].as_u64()), (Some(2), Some(2)), "{v}");
    // Each arm: two 2 s windows at 1 kHz, less the settling second after each switch.
    let (off, on) = (v["off"]["cycles"].as_u64().unwrap(), v["on"]["cycles"].as_u64().unwrap());
    assert!(off > 0 && off <= 2 * 1000, "{v}");
    assert!(on > 0 && on <= 2 * 1000, "{v}");
    assert!(v["on"]["misses"].as_u64().unwrap() <= on);
    assert!(v["viz_samples_received"].as_u64().unwrap() > 0, "{v}");
    // The run's per-tick log, and a recording of each attached window.
    let run = dir.join("bridge-1000-viz-windows");
    let bytes = std::fs::read(run.join("ticks.u32")).unwrap();
    assert_eq!(bytes.len() % 4, 0);
    let ticks: Vec<u32> = bytes.chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    let plant = json(&run.join("plant.json"));
    assert_eq!(ticks.len() as u64, plant["cycles"].as_u64().unwrap());
    // The log agrees with the plant's counts (the answer to the last sample is counted after
    // the loop, outside the log).
    let missed = ticks.iter().filter(|&&t| t == u32::MAX).count() as u64;
    let on_time = ticks.iter().filter(|&&t| t != 0 && t != u32::MAX).count() as u64;
    let (misses, answered) = (plant["deadline_misses"].as_u64().unwrap(), plant["on_time_commands"].as_u64().unwrap());
    assert!(missed <= misses && misses <= missed + 1, "{missed} in the log, {misses} counted");
    assert!(on_time <= answered && answered <= on_time + 1, "{on_time} in the log, {answered} counted");
    assert_eq!(ticks[0], 0, "no answer is due at tick 0");
    // ... and its interval log has a histogram per second of the run.
    let hlog = std::fs::read_to_string(run.join("plant_round_trip.hlog")).unwrap();
    let intervals = hlog.lines().filter(|l| l.starts_with(|c: char| c.is_ascii_digit())).count() as u64;
    assert_eq!(intervals, (ticks.len() as u64).div_ceil(1000), "{hlog}");
    for w in [1, 3] {
        assert!(run.join(format!("viz-{w}.rrd")).is_file(), "viz-{w}.rrd");
        let log = std::fs::read_to_string(run.join(format!("viz-{w}.log"))).unwrap();
        assert!(log.contains("pinned to CPU 0"), "{log}");
    }
}

#[test]
fn record_windows_alternate_in_one_run_and_the_file_holds_the_recorded_ones_only() {
    let dir = scratch("stress-record");
    let out = std::process::Command::new(bin("hil"))
        .args(["stress", "--rates", "1000", "--duration-s", "0.3", "--record", "--windows", "4"])
        .args(["--window-s", "2", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("recorded in 2 windows") && stdout.contains("noise floor"), "{stdout}");
    let r = json(&dir.join("stress.json"));
    let v = &r["record_effect"][0];
    assert_eq!((v["windows_off"].as_u64(), v["windows_on"].as_u64()), (Some(2), Some(2)), "{v}");
    let (off, on) = (v["off"]["cycles"].as_u64().unwrap(), v["on"]["cycles"].as_u64().unwrap());
    assert!(off > 0 && off <= 2 * 1000 && on > 0 && on <= 2 * 1000, "{v}");
    // The plant's windows are ticks 0-1999 (paused), 2000-3999 (recorded), and so on.
    let plant = json(&dir.join("bridge-1000-record-windows").join("plant.json"));
    let stalled = plant["stalled_ticks"].as_u64().unwrap();
    let rec = Recording::read(&dir.join("record-windows-1000.mcap")).unwrap();
    let recorded = |k: u64| (k / 2000) % 2 == 1;
    assert!(rec.samples.iter().all(|s| recorded(s.seq)), "a sample of a paused window was recorded");
    assert_eq!(v["recorded_samples"].as_u64(), Some(rec.samples.len() as u64), "{v}");
    assert!(rec.samples.len() as u64 + stalled >= 4000, "{} samples, {stalled} skipped", rec.samples.len());
    assert!(v["recording_paused"].as_u64().unwrap() + stalled >= 4000, "{v}");
    assert_eq!(v["recording_lost"].as_u64(), Some(0), "{v}");
    let switches: Vec<(String, u64)> = rec
        .events
        .iter()
        .filter_map(|e| {
            let kind = serde_json::to_value(&e.kind).unwrap()["event"].as_str().unwrap().to_string();
            kind.starts_with("recording_").then_some((kind, e.tick))
        })
        .collect();
    let expected = [("recording_paused", 0), ("recording_resumed", 2000), ("recording_paused", 4000)];
    let expected: Vec<(String, u64)> = expected.iter().map(|(k, t)| (k.to_string(), *t)).collect();
    assert_eq!(switches[..3], expected[..], "{switches:?}");
}

#[test]
fn stress_refuses_bad_flags() {
    for args in [
        &["stress", "--rates", "5"][..],
        &["stress", "--load", "gpu"][..],
        &["stress", "--wait", "nap"][..],
        &["stress", "--viz", "--viz-windows", "2"][..],
        &["stress", "--record", "--window-s", "1"][..],
        &["stress", "--viz", "--viz-priority", "high"][..],
        &["stress", "--bogus"][..],
        &["run", "--mode", "psychic"][..],
        &["run", "--rate-hz", "1e20"][..],
        &["run", "--duration-s", "nan"][..],
        &["run", "--duration-s", "1e20"][..],
        &["run", "--rate-hz", "0"][..],
        &["run", "--rate-hz", "nan"][..],
        &["experiment", "passive", "--freqs", "6000"][..],
    ] {
        let out = std::process::Command::new(bin("hil")).args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    }
}

#[test]
fn hil_exits_1_on_a_runtime_failure() {
    // The run folder cannot be made (its parent is a file).
    let file = std::env::temp_dir().join(format!("hil-cli-{}", std::process::id()));
    std::fs::write(&file, "not a folder").unwrap();
    let out = std::process::Command::new(bin("hil"))
        .args(["run", "--duration-s", "0.1", "--viz", "none", "--out", file.join("run").to_str().unwrap()])
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&file);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("hil: error: "), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
}
