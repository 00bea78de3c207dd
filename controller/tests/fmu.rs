//! An FMU as the control law, on the FMI 2.0 fixture (`tests/fixtures/fmu2-gain`: Out1 = T0 -
//! k·In1, Simulink's port names, a map file), built here with the system's C compiler and the
//! FMI 2.0 headers of the vendored fmi-sys, and packed as an FMU: its answers, its time, its
//! errors counted and flagged, and every broken FMU refused by name.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use std::io::Write;
use std::path::{Path, PathBuf};

use bridge::{SensorSample, command_flags};
use bridge_runtime::scratch::Scratch;
use controller::ControlLaw;
use controller::fmu::{FmuError, FmuLaw, FmuParam, FmuSource, MapFile};

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/fmu2-gain");
const HEADERS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../vendor/fmi-sys/fmi-standard2/headers");

/// The fixture's shared library, built once into `dir`.
fn library(dir: &Path) -> PathBuf {
    let so = dir.join("gain.so");
    let out = std::process::Command::new("cc")
        .args(["-shared", "-fPIC", "-O1", "-Wall", "-Werror", "-o"])
        .arg(&so)
        .arg(Path::new(FIXTURE).join("gain.c"))
        .arg(format!("-I{HEADERS}"))
        .arg("-lm")
        .output()
        .expect("cc runs");
    assert!(out.status.success(), "cc: {}", String::from_utf8_lossy(&out.stderr));
    so
}

/// An FMU of `entries` (name, bytes) at `dir/name`.
fn pack(dir: &Path, name: &str, entries: &[(&str, Vec<u8>)]) -> PathBuf {
    let path = dir.join(name);
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    for (entry, bytes) in entries {
        zip.start_file(*entry, zip::write::SimpleFileOptions::default()).unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
    path
}

/// The fixture as an FMU, its model description changed by `edit`.
fn fixture(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let xml = std::fs::read_to_string(Path::new(FIXTURE).join("modelDescription.xml")).unwrap();
    let so = std::fs::read(library(dir)).unwrap();
    pack(dir, name, &[("modelDescription.xml", edit(xml).into_bytes()), ("binaries/linux64/gain.so", so)])
}

fn map() -> MapFile {
    toml::from_str(
        r#"[map]
In1 = "load_cell_force_n"
In2 = "sim_time_s"
Out1 = "torque_demand_nm""#,
    )
    .unwrap()
}

fn load(fmu: &Path, map: Option<&MapFile>, params: &[&str], dir: &Path) -> Result<FmuLaw, FmuError> {
    let params: Vec<FmuParam> = params.iter().map(|p| p.parse().unwrap()).collect();
    FmuLaw::load(&FmuSource { fmu, map, params: &params, unpack_in: dir })
}

fn sample(t: f64, force_n: f64) -> SensorSample {
    let mut s = SensorSample { sim_time_s: t, ..SensorSample::default() };
    s.channels.load_cell_force_n = force_n;
    s
}

#[test]
fn the_fixture_answers_as_designed_and_its_time_follows_the_samples() {
    let dir = Scratch::new("fmu-answers").unwrap();
    let fmu = fixture(&dir, "gain.fmu", |x| x);
    let mut law = load(&fmu, Some(&map()), &["T0=0.5"], &dir).unwrap();
    law.run_started();
    // Tick by tick, then after two skipped samples (one step covers three ticks).
    for (t, f) in [(0.0, 100.0), (1e-4, 200.0), (2e-4, -50.0), (5e-4, 1000.0)] {
        let d = law.step(&sample(t, f));
        assert_eq!(d, controller::Demand::torque(0.5 - 1e-4 * f), "at {t} s");
    }
    assert_eq!(law.errors(), (0, None), "the fixture checks each step's start and end");
    // A second plant run: the FMU is reset and initialised again at its first sample's time.
    law.run_ended();
    law.run_started();
    assert_eq!(law.step(&sample(0.0, 10.0)).torque_nm, 0.5 - 1e-3);
    assert_eq!(law.step(&sample(1e-4, 20.0)).torque_nm, 0.5 - 2e-3);
    assert_eq!(law.errors().0, 0);
    assert!(law.name().contains("gain"), "{}", law.name());
}

#[test]
fn its_tunable_parameter_is_listed_with_unit_and_range_and_changes_the_answer() {
    let dir = Scratch::new("fmu-tune").unwrap();
    let fmu = fixture(&dir, "gain.fmu", |x| x);
    let mut law = load(&fmu, Some(&map()), &[], &dir).unwrap();
    let specs = law.parameters();
    assert_eq!(specs.len(), 1, "T0 and the fault times are fixed, k is tunable: {specs:?}");
    assert_eq!((specs[0].name, specs[0].unit), ("k", "N.m/N"));
    assert!(specs[0].range.check(2e-3).is_err() && specs[0].range.check(5e-4).is_ok());
    assert_eq!(law.parameter("k"), Some(1e-4));
    law.run_started();
    assert_eq!(law.step(&sample(0.0, 100.0)).torque_nm, 1.0 - 1e-2);
    law.set_parameter("k", 5e-4);
    assert_eq!(law.parameter("k"), Some(5e-4));
    assert_eq!(law.step(&sample(1e-4, 100.0)).torque_nm, 1.0 - 5e-2);
    // A new plant run resets the FMU; the live change stands, as ours do.
    law.run_ended();
    law.run_started();
    assert_eq!(law.step(&sample(0.0, 100.0)).torque_nm, 1.0 - 5e-2);
    assert_eq!(law.parameter("k"), Some(5e-4));
}

#[test]
fn a_failed_step_or_a_nan_is_counted_and_flagged_and_fatal_ends_the_law() {
    let dir = Scratch::new("fmu-errors").unwrap();
    let fmu = fixture(&dir, "gain.fmu", |x| x);
    for (param, text) in [("fail_at_s=2e-4", "doStep: fmi2Error"), ("nan_at_s=2e-4", "not finite")] {
        let mut law = load(&fmu, Some(&map()), &[param], &dir).unwrap();
        law.run_started();
        let good = law.step(&sample(1e-4 * 0.0, 100.0));
        let _ = law.step(&sample(1e-4, 100.0));
        let held = law.step(&sample(2e-4, 300.0));
        assert_eq!(held.torque_nm, good.torque_nm, "{param}: the last demand is held");
        assert_eq!(held.flags, command_flags::OUTPUT_LIMITED, "{param}");
        let (count, last) = law.errors();
        assert_eq!(count, 1, "{param}");
        assert!(last.as_ref().is_some_and(|l| l.contains(text)), "{param}: {last:?}");
        assert_eq!(law.failure(), None, "{param}: an error is not fatal");
    }
    let mut law = load(&fmu, Some(&map()), &["fatal_at_s=1e-4"], &dir).unwrap();
    law.run_started();
    law.step(&sample(0.0, 1.0));
    law.step(&sample(1e-4, 1.0));
    assert!(law.failure().is_some_and(|f| f.contains("doStep: fmi2Fatal at 0.000100 s")), "{:?}", law.failure());
}

/// The refusal of `fmu` (loaded with the fixture's map and `params`), as text.
fn refusal(fmu: &Path, map: Option<&MapFile>, params: &[&str], dir: &Path) -> String {
    match load(fmu, map, params, dir) {
        Ok(_) => panic!("{} was loaded", fmu.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_broken_fmu_is_refused_naming_what_is_wrong() {
    let dir = Scratch::new("fmu-broken").unwrap();
    let good = fixture(&dir, "gain.fmu", |x| x);
    let not_zip = dir.join("not.fmu");
    std::fs::write(&not_zip, b"PK no zip").unwrap();
    assert!(refusal(&not_zip, None, &[], &dir).contains("not a zip archive"));
    let escape = pack(&dir, "escape.fmu", &[("../evil.txt", b"x".to_vec())]);
    assert!(refusal(&escape, None, &[], &dir).contains("outside the FMU's folder"));
    assert!(!dir.join("evil.txt").exists() && !dir.parent().unwrap().join("evil.txt").exists());
    let me_only = fixture(&dir, "me.fmu", |x| {
        let (a, b) = (x.find("<CoSimulation").unwrap(), x.find("<UnitDefinitions>").unwrap());
        format!("{}<ModelExchange modelIdentifier=\"gain\"/>\n  {}", &x[..a], &x[b..])
    });
    assert!(
        refusal(&me_only, None, &[], &dir).contains("model exchange only"),
        "{}",
        refusal(&me_only, None, &[], &dir)
    );
    let no_output = refusal(&good, None, &[], &dir);
    assert!(no_output.contains("torque_demand_nm") && no_output.contains("--fmu-map"), "{no_output}");
    let mut wrong: MapFile = map();
    wrong.map.insert("In9".into(), "p1_pa".into());
    assert!(refusal(&good, Some(&wrong), &[], &dir).contains("`In9`"));
    let mut unknown_field = map();
    unknown_field.map.insert("In1".into(), "load_force".into());
    assert!(refusal(&good, Some(&unknown_field), &[], &dir).contains("no contract field"));
    let mut output_as_input = map();
    output_as_input.map.insert("Out1".into(), "p2_pa".into());
    output_as_input.map.insert("steps".into(), "torque_demand_nm".into());
    assert!(refusal(&good, Some(&output_as_input), &[], &dir).contains("is not an input"));
    let range = refusal(&good, Some(&map()), &["k=0.5"], &dir);
    assert!(range.contains("`k`") && range.contains("outside its declared range"), "{range}");
    assert!(refusal(&good, Some(&map()), &["In1=1"], &dir).contains("not a Float64/Real parameter"));
}
