//! `hil stress` produces its table and report (figures are reported, never asserted).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use common::*;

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
        assert!(row["misses"].as_u64().unwrap() <= cycles);
        assert!(row["round_trip"]["count"].as_u64().unwrap() > 0, "{row}");
    }
    assert_eq!(r["ratios"].as_array().unwrap().len(), 2);
    assert!(r["lockstep_steps_per_s"].as_f64().unwrap() > 0.0);
    assert!(r["machine"]["cpus"].as_u64().unwrap() >= 1);
}

#[test]
fn stress_refuses_bad_flags() {
    for args in [&["stress", "--rates", "5"][..], &["stress", "--load", "gpu"][..], &["stress", "--wait", "nap"][..]] {
        let out = std::process::Command::new(bin("hil")).args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    }
}
