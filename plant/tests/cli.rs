//! The `plant` binary: bad input gives a one-line error and exit status 2, never a panic.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code: a failed set-up is a failed test

use std::process::Command;

fn plant(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_plant")).args(args).output().expect("run plant");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn with_config(text: &str, args: &[&str]) -> (i32, String, String) {
    let dir = bridge_runtime::scratch::Scratch::new(&format!("plant-cli-{}", text.as_ptr() as usize)).unwrap();
    let path = dir.join("p.toml");
    std::fs::write(&path, text).unwrap();
    let mut all: Vec<&str> = args.to_vec();
    let p = path.to_str().unwrap().to_string();
    all.extend(["--config", &p]);
    plant(&all)
}

#[test]
fn bad_parameter_files_give_one_line_and_status_2() {
    let cases = [
        ("[motor]\ninertia_kg_m2 = -1.0\n", "motor.inertia_kg_m2"),
        ("[motor]\ninertia_kg_m2 = nan\n", "motor.inertia_kg_m2"),
        ("[fluid]\nbulk_modulus_pa = 0.0\n", "fluid.bulk_modulus_pa"),
        ("[cylinder]\nleakage_m3_per_s_pa = -1e-13\n", "cylinder.leakage_m3_per_s_pa"),
        ("[motor]\ninertia = 1.0\n", "unknown field `inertia`"),
        ("[integration]\nmax_substep_s = 1e-300\n", "integration.max_substep_s"),
        ("[nonsense]\n", "unknown field `nonsense`"),
        ("[motor]\ninertia_kg_m2 = \"heavy\"\n", ":2:"),
        ("this is not toml", ":1:"),
    ];
    for (text, needle) in cases {
        for sub in [&["params", "--print"][..], &["simulate", "--settle-s", "0", "--measure-s", "0.1"][..]] {
            let (code, stdout, stderr) = with_config(text, sub);
            assert_eq!(code, 2, "{text:?}: {stderr}");
            assert_eq!(stderr.trim_end().lines().count(), 1, "{text:?}: {stderr}");
            assert!(stderr.contains(needle), "{text:?}: {stderr}");
            assert!(!stderr.contains("panicked"), "{stderr}");
            assert!(stdout.is_empty(), "{stdout}");
        }
    }
    let (code, _, stderr) = plant(&["params", "--config", "/nonexistent/p.toml"]);
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1);
}

#[test]
fn bad_flags_give_status_2() {
    for args in [
        &["simulate", "--freq-hz", "nan"][..],
        &["simulate", "--freq-hz", "-3"][..],
        &["simulate", "--rate-hz", "0"][..],
        &["simulate", "--freq-hz", "6000"][..],
        &["simulate", "--frobnicate"][..],
        &["linear", "--table", "2"][..],
        &["run", "--tick-log", "--duration-s", "1"][..], // no --out
        &["run", "--tick-log", "--out", "/tmp"][..],     // no --duration-s
    ] {
        let (code, _, stderr) = plant(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn params_print_round_trips_through_the_loader() {
    let (code, defaults, _) = plant(&["params", "--print"]);
    assert_eq!(code, 0);
    assert!(defaults.contains("stiffness_n_per_m = 14600000.0"), "{defaults}");
    let (code, again, stderr) = with_config(&defaults, &["params", "--print"]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(again, defaults);
}

#[test]
fn simulate_writes_json_and_csv() {
    let dir = bridge_runtime::scratch::Scratch::new("plant-sim").unwrap();
    let (json, csv) = (dir.join("r.json"), dir.join("r.csv"));
    let (code, stdout, stderr) = plant(&[
        "simulate",
        "--freq-hz",
        "20",
        "--mean-torque-nm",
        "1",
        "--torque-amplitude-nm",
        "0.58",
        "--torque-phase-deg",
        "95",
        "--settle-s",
        "0.5",
        "--json",
        json.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("apparent stiffness"));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in [
        "freq_hz",
        "apparent_stiffness_rms_kn_per_mm",
        "apparent_stiffness_fundamental_kn_per_mm",
        "net_force_rms_n",
        "fundamental_phase_deg",
        "p1_bar_min",
        "p1_bar_max",
        "p2_bar_min",
        "p2_bar_max",
        "torque_peak_nm",
        "saturated",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert!(v["apparent_stiffness_rms_kn_per_mm"].as_f64().unwrap() < 4.0, "{v}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("time_s,torque_demand_nm,applied_torque_nm,load_cell_force_n,p1_pa"));
    assert_eq!(lines.count(), 15_000, "0.5 s settle + 1 s measure at 10 kHz");
}

#[test]
fn linear_reports_both_tables() {
    let (code, out, _) = plant(&["linear", "--table", "1"]);
    assert_eq!(code, 0);
    assert!(out.contains("26.11 Hz"), "{out}");
    let (code, out, _) = plant(&["linear"]);
    assert_eq!(code, 0);
    assert!(out.contains("2273.5 rad/m"), "{out}");
}

#[test]
fn unknown_flags_and_values_outside_their_set_exit_2_and_a_runtime_failure_1() {
    for args in [
        &["run", "--bogus"][..],
        &["run", "--wait", "sometimes"][..],
        &["run", "--rate-hz", "nan"][..],
        &["run", "--rate-hz", "0"][..],
        &["run", "--rt-priority", "100"][..],
        &["linear", "--table", "2"][..],
    ] {
        let (code, _, stderr) = plant(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with("plant: error: "), "{stderr}");
    }
    // No controller comes: a failure at run time, not bad input.
    let ns = format!("cli-exit-{}", std::process::id());
    let dir = bridge_runtime::scratch::Scratch::new("plant-exit").unwrap();
    let summary = dir.join(format!("{ns}.json"));
    let (code, _, stderr) =
        plant(&["run", "--namespace", &ns, "--start-timeout-s", "0.3", "--summary", summary.to_str().unwrap()]);
    assert_eq!(code, 1, "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("no controller connected"), "{stderr}");
    // The failed run's summary is written all the same, with why it failed.
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert!(s["error"].as_str().is_some_and(|e| e.contains("no controller connected")), "{s}");
}

#[test]
fn the_models_envelope_is_kept_beyond_the_stroke_refused_and_left_flagged() {
    // Beyond the cylinder's ±5 mm stroke: refused.
    let (code, _, stderr) = plant(&["simulate", "--amplitude-mm", "30"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("stroke"), "{stderr}");
    // 1 mm at 20 Hz drives the line pressures far beyond the 200 bar sensors: reported.
    let dir = bridge_runtime::scratch::Scratch::new("plant-envelope").unwrap();
    let json = dir.join("r.json");
    let args = ["simulate", "--amplitude-mm", "1", "--settle-s", "0.2", "--measure-s", "0.1", "--json"];
    let (code, stdout, stderr) = plant(&[&args[..], &[json.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("OUTSIDE THE MODEL'S ENVELOPE"), "{stdout}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v["envelope_ticks"].as_u64().unwrap() > 0, "{v}");
    assert!(v["p1_bar_max"].as_f64().unwrap() <= 200.0 + 1e-9, "readings saturate at the sensors' range: {v}");
    // The paper's 0.18 mm stays inside.
    let args = ["simulate", "--settle-s", "0.2", "--measure-s", "0.1", "--json"];
    let (code, stdout, _) = plant(&[&args[..], &[json.to_str().unwrap()]].concat());
    assert_eq!(code, 0);
    assert!(!stdout.contains("OUTSIDE"), "{stdout}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["envelope_ticks"], 0, "{v}");
    // A load cell of ±1 kN is too small for the 2.6 kN the flex plate transmits at 0.18 mm.
    let config = dir.join("small-load-cell.toml");
    std::fs::write(&config, "[sensors]\nload_cell_range_n = 1000.0\n").unwrap();
    let (code, stdout, _) =
        plant(&[&args[..], &[json.to_str().unwrap(), "--config", config.to_str().unwrap()]].concat());
    assert_eq!(code, 0);
    assert!(stdout.contains("OUTSIDE"), "{stdout}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v["envelope_ticks"].as_u64().unwrap() > 0, "{v}");
}

#[test]
fn bad_timelines_give_one_line_and_status_2_before_the_run() {
    let dir = bridge_runtime::scratch::Scratch::new("plant-timeline").unwrap();
    let cases = [
        ("[[change]]\nat_s = 0.5\nfrequency = 18.0\n", "unknown field `frequency`"),
        ("[[change]]\nat_s = -0.5\n", "change 1: `at_s`"),
        ("[[change]]\nat_s = 1.0\nfreq_hz = 0.0\n", "change 1: `freq_hz`"),
        ("[[change]]\nat_s = 1.0\nramp_s = 1.0\n[[change]]\nat_s = 1.5\n", "change 2: starts at 1.5"),
        ("[[change]]\nat_s = 1.0\namplitude_mm = 50.0\n", "stroke"),
    ];
    for (i, (text, needle)) in cases.into_iter().enumerate() {
        let path = dir.join(format!("t{i}.toml"));
        std::fs::write(&path, text).unwrap();
        // No controller: a timeline that passed would wait 1 s for one, then fail with status 1.
        let ns = format!("timeline-{}", std::process::id());
        let args = ["run", "--namespace", &ns, "--lockstep", "--duration-s", "1", "--start-timeout-s", "1"];
        let args = [&args[..], &["--timeline", path.to_str().unwrap()]].concat();
        let (code, _, stderr) = plant(&args);
        assert_eq!((code, stderr.trim_end().lines().count()), (2, 1), "{text:?}: {stderr}");
        assert!(stderr.contains(needle), "{text:?}: {stderr}");
    }
}
