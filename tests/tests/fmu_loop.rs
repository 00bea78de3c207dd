//! A co-simulation FMU as the controller of a real loop: `controller run --fmu` (the FMI 2.0
//! fixture of `controller/tests/fixtures/fmu2-gain`, its ports mapped by a map file) against
//! `plant run --lockstep`: both exit 0, every sample accounted, no FMU error, and every answer in
//! the recording the one the FMU is designed to give, `T0 - k·force`, to the sample it answers.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use bridge_runtime::accounting::Accounting;
use common::*;

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../controller/tests/fixtures/fmu2-gain");
const HEADERS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../vendor/fmi-sys/fmi-standard2/headers");

/// The fixture built with the system's C compiler and packed as `dir/gain.fmu`.
fn fixture(dir: &Path) -> PathBuf {
    let so = dir.join("gain.so");
    let out = std::process::Command::new("cc")
        .args(["-shared", "-fPIC", "-O1", "-o"])
        .arg(&so)
        .arg(Path::new(FIXTURE).join("gain.c"))
        .arg(format!("-I{HEADERS}"))
        .arg("-lm")
        .output()
        .unwrap();
    assert!(out.status.success(), "cc: {}", String::from_utf8_lossy(&out.stderr));
    let fmu = dir.join("gain.fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
    let xml = std::fs::read(Path::new(FIXTURE).join("modelDescription.xml")).unwrap();
    for (name, bytes) in [("modelDescription.xml", xml), ("binaries/linux64/gain.so", std::fs::read(&so).unwrap())] {
        zip.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
        zip.write_all(&bytes).unwrap();
    }
    zip.finish().unwrap();
    fmu
}

#[test]
fn an_fmu_controls_a_lock_step_loop_every_sample_accounted_its_answers_as_designed() {
    let _turn = one_at_a_time();
    let dir = scratch("fmu-loop");
    let ns = namespace("fmu-loop");
    let fmu = fixture(&dir);
    let map = map_file(&dir);
    let (c_json, p_json, mcap) = (dir.join("controller.json"), dir.join("plant.json"), dir.join("run.mcap"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let (c_log, p_log) = (dir.join("controller.log"), dir.join("plant.log"));
    let c_args = ["run", "--namespace", &ns, "--fmu", &s(&fmu), "--fmu-map", &s(&map), "--fmu-param", "T0=0.8"];
    let more = ["--fmu-param", "k=2e-4", "--on-plant-end", "exit", "--summary", &s(&c_json), "--out", &s(&dir)];
    let mut controller = spawn("controller", &[&c_args[..], &more[..]].concat(), &c_log);
    wait_for_text(&c_log, "waiting for a plant", 0, Duration::from_secs(30));
    let p_args = ["run", "--namespace", &ns, "--lockstep", "--duration-s", "0.5", "--summary", &s(&p_json)];
    let mut plant = spawn("plant", &[&p_args[..], &["--record", &s(&mcap)]].concat(), &p_log);
    assert_eq!(wait(&mut plant, Duration::from_secs(60), &p_log), 0, "plant");
    assert_eq!(wait(&mut controller, Duration::from_secs(30), &c_log), 0, "controller");

    let p: bridge::summary::PlantSummary = serde_json::from_str(&std::fs::read_to_string(&p_json).unwrap()).unwrap();
    let c: bridge::summary::ControllerSummary =
        serde_json::from_str(&std::fs::read_to_string(&c_json).unwrap()).unwrap();
    let accounting = Accounting::of(&p, &c);
    assert!(accounting.accounted, "{accounting:?}");
    assert_eq!((c.fmu_errors, c.fmu_last_error.as_deref(), c.mode.as_str()), (0, None, "fmu gain"));
    assert_eq!(c.commands_sent, 5000, "{c:?}");
    let unpacked: Vec<_> = std::fs::read_dir(&dir).unwrap().filter_map(Result::ok).map(|e| e.file_name()).collect();
    assert!(
        !unpacked.iter().any(|n| n.to_string_lossy().starts_with("fmu-")),
        "the FMU's folder outlived it: {unpacked:?}"
    );

    assert_eq!(answered_as_designed(&mcap, &dir), 5000, "every sample's answer is in the recording");
}

/// The map file of the fixture's ports.
fn map_file(dir: &Path) -> PathBuf {
    let map = dir.join("map.toml");
    std::fs::write(&map, "[map]\nIn1 = \"load_cell_force_n\"\nIn2 = \"sim_time_s\"\nOut1 = \"torque_demand_nm\"\n")
        .unwrap();
    map
}

/// The answers in the recording, each checked: the FMU's design (T0 = 0.8, k = 2e-4), to the
/// sample it answered.
fn answered_as_designed(mcap: &Path, dir: &Path) -> usize {
    let csv = dir.join("run.csv");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let out = std::process::Command::new(bin("hil")).args(["inspect", &s(mcap), "--csv", &s(&csv)]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (force, torque) = (col("load_cell_force_n"), col("torque_demand_nm"));
    let mut answered = 0;
    for line in text.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let Ok(t) = cells[torque].parse::<f64>() else { continue };
        let f: f64 = cells[force].parse().unwrap();
        assert_eq!(t, 0.8 - 2e-4 * f, "{line}");
        answered += 1;
    }
    answered
}

/// `hil run --controller-fmu`, the FMU's map and parameters given to hil as to `controller run`:
/// exit 0, accounted, the summary naming the FMU, its answers as designed.
#[test]
fn hil_run_tests_an_fmu_with_its_map_and_parameters() {
    let _turn = one_at_a_time();
    let dir = scratch("fmu-hil-run");
    let fmu = fixture(&dir);
    let (map, run, mcap) = (map_file(&dir), dir.join("run"), dir.join("run.mcap"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let (code, out) = hil_lockstep(
        "0.5",
        &run,
        &[
            "--record",
            &s(&mcap),
            "--controller-fmu",
            &s(&fmu),
            "--fmu-map",
            &s(&map),
            "--fmu-param",
            "T0=0.8",
            "--fmu-param",
            "k=2e-4",
        ],
    );
    assert_eq!(code, 0, "{out}");
    let summary = json(&run.join("summary.json"));
    assert_eq!(summary["controller_fmu"].as_str(), Some(s(&fmu).as_str()), "{summary}");
    assert_eq!(summary["accounting"]["accounted"], true, "{summary}");
    let c = json(&run.join("controller.json"));
    assert_eq!((c["fmu_errors"].as_u64(), c["mode"].as_str()), (Some(0), Some("fmu gain")), "{c}");
    assert_eq!(answered_as_designed(&mcap, &dir), 5000);

    // The same keys in a spec file.
    let spec = dir.join("spec.toml");
    let keys =
        format!("controller_fmu = {:?}\nfmu_map = {:?}\nfmu_param = [\"T0=0.8\", \"k=2e-4\"]\n", s(&fmu), s(&map));
    std::fs::write(&spec, keys).unwrap();
    let (again, mcap) = (dir.join("again"), dir.join("again.mcap"));
    let (code, out) = hil(&[
        "run",
        "--spec",
        &s(&spec),
        "--lockstep",
        "--duration-s",
        "0.2",
        "--viz",
        "none",
        "--out",
        &s(&again),
        "--record",
        &s(&mcap),
    ]);
    assert_eq!(code, 0, "{out}");
    assert_eq!(json(&again.join("summary.json"))["controller_fmu"].as_str(), Some(s(&fmu).as_str()));
    assert_eq!(answered_as_designed(&mcap, &dir), 2000);
}

/// An FMU the controller refuses (not a zip, an FMU's option without one) is hil's bad input:
/// exit 2, the reason named.
#[test]
fn hil_refuses_a_broken_fmu_with_exit_2() {
    let _turn = one_at_a_time();
    let dir = scratch("fmu-hil-broken");
    let bad = dir.join("bad.fmu");
    std::fs::write(&bad, b"not a zip").unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let run = ["run", "--lockstep", "--duration-s", "0.2", "--viz", "none", "--out", &s(&dir.join("run"))];
    let (code, out) = hil(&[&run[..], &["--controller-fmu", &s(&bad)]].concat());
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("zip"), "{out}");
    let (code, out) = hil(&[&run[..], &["--fmu-param", "k=1"]].concat());
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("need --controller-fmu"), "{out}");
}
