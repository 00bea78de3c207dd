//! Our adaptive law as an FMU (`controller export-fmu`): FMPy, an independent FMI
//! implementation, validates and runs it; under `hil run --lockstep --controller-fmu` it gives
//! the native law's force figures bit for bit (the same code behind both: its recording replays
//! against our law with every answer the same), with the flags an
//! export bakes in as with the same flags given to our law; it passes the shipped suite; and the
//! export refuses what it cannot make (exit 2, naming why).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::io::Read;
use std::path::Path;
use std::process::Command;

use common::*;

/// `controller export-fmu OUT FLAGS`: its exit code and output.
fn export(out: &Path, flags: &[&str]) -> (i32, String) {
    let o = Command::new(bin("controller")).arg("export-fmu").arg(out).args(flags).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    (o.status.code().unwrap_or(-1), text)
}

/// The summary's `force` of `hil run --lockstep` with `flags`, in `dir`.
fn lockstep_force(dir: &Path, flags: &[&str]) -> serde_json::Value {
    let out = dir.to_str().unwrap();
    let (code, text) =
        hil(&[&["run", "--lockstep", "--duration-s", "2", "--viz", "none", "--out", out], flags].concat());
    assert_eq!(code, 0, "{text}");
    let summary = json(&dir.join("summary.json"));
    assert_eq!(summary["accounting"]["accounted"], true, "{summary}");
    let c = json(&dir.join("controller.json"));
    assert_eq!(c["fmu_errors"].as_u64().unwrap_or(0), 0, "{c}");
    assert!(summary["force"].is_object(), "{summary}");
    summary["force"].clone()
}

/// A file of the FMU's archive.
fn entry(fmu: &Path, name: &str) -> String {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut text = String::new();
    zip.by_name(name).unwrap().read_to_string(&mut text).unwrap();
    text
}

#[test]
fn fmpy_validates_and_runs_our_fmu_and_under_hil_it_is_our_law_bit_for_bit() {
    let _turn = one_at_a_time();
    let dir = scratch("fmu-export");
    let fmu = dir.join("adaptive.fmu");
    let (code, out) = export(&fmu, &[]);
    assert_eq!(code, 0, "{out}");

    let check = "import sys\nfrom fmpy import simulate_fmu\nfrom fmpy.validation import validate_fmu\n\
                 problems = validate_fmu(sys.argv[1])\nprint(problems)\nassert not problems\n\
                 r = simulate_fmu(sys.argv[1], stop_time=0.01, step_size=1e-4, output=['torque_demand_nm'])\n\
                 print(len(r), r['torque_demand_nm'][-1])\n";
    let o = Command::new(fmpy()).args(["-c", check]).arg(&fmu).output().unwrap();
    let said = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "FMPy: {said}");

    let native = lockstep_force(&dir.join("native"), &[]);
    let rec = dir.join("fmu.mcap");
    let as_fmu = lockstep_force(
        &dir.join("fmu"),
        &["--controller-fmu", fmu.to_str().unwrap(), "--record", rec.to_str().unwrap()],
    );
    assert_eq!(as_fmu, native, "the FMU's force figures are the native law's");
    // Its recording replayed against our law (its flags named: ours answers): every answer the same.
    let (code, text) = hil(&[
        "replay",
        rec.to_str().unwrap(),
        "--controller-flags",
        "--gain 0.7",
        "--out",
        dir.join("replay").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("20000 answers compared, 0 outside"), "{text}");

    // hil stress: the FMU's rows beside our native law's, in the same run.
    let stress = dir.join("stress");
    let (code, text) = hil(&[
        "stress",
        "--rates",
        "1000",
        "--duration-s",
        "0.5",
        "--out",
        stress.to_str().unwrap(),
        "--controller-fmu",
        fmu.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    let report = json(&stress.join("stress.json"));
    let rows = report["rows"].as_array().unwrap();
    for kind in ["bridge", "native"] {
        let row = rows.iter().find(|r| r["transport"] == kind).unwrap_or_else(|| panic!("no {kind} row: {report}"));
        assert!(row["controller_compute_p50_ns"].as_u64().is_some_and(|ns| ns > 0), "{row}");
    }
    assert!(text.contains("the FMU's step"), "{text}");

    // Flags baked in: the description's start values, and the law they make.
    let tuned = dir.join("tuned.fmu");
    let (code, out) = export(&tuned, &["--gain", "0.3", "--mean-torque-nm", "0.5"]);
    assert_eq!(code, 0, "{out}");
    let xml = entry(&tuned, "modelDescription.xml");
    assert!(xml.contains(r#"name="gain""#) && xml.contains(r#"start="0.3""#), "{xml}");
    let native = lockstep_force(&dir.join("native-tuned"), &["--gain", "0.3", "--mean-torque-nm", "0.5"]);
    let as_fmu = lockstep_force(&dir.join("fmu-tuned"), &["--controller-fmu", tuned.to_str().unwrap()]);
    assert_eq!(as_fmu, native, "the baked flags make the law the same flags make");
}

#[test]
fn the_shipped_suite_passes_with_our_law_as_an_fmu() {
    let _turn = one_at_a_time();
    let dir = scratch("fmu-suite");
    let fmu = dir.join("adaptive.fmu");
    assert_eq!(export(&fmu, &[]).0, 0);
    let suite = repo().join("tests/scenarios");
    let (code, out) = hil_in(&dir, &["test", suite.to_str().unwrap(), "--controller-fmu", fmu.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
}

#[test]
fn the_export_refuses_what_it_cannot_make_with_exit_2() {
    let dir = scratch("fmu-export-bad");
    let fmu = dir.join("x.fmu");
    for (flags, said) in [(&["--mode", "sine"][..], "adaptive"), (&["--gain", "2"][..], "--gain")] {
        let (code, out) = export(&fmu, flags);
        assert_eq!(code, 2, "{flags:?}: {out}");
        assert!(out.contains(said), "{flags:?}: {out}");
    }
    assert!(!fmu.exists(), "a refused export writes no FMU");
    // A controller without the FMU's library beside it names the command that builds it.
    let lone = dir.join("controller");
    std::fs::copy(bin("controller"), &lone).unwrap();
    let o = Command::new(&lone).arg("export-fmu").arg(&fmu).output().unwrap();
    let said = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{said}");
    assert!(said.contains("cargo build --release -p controller-fmu"), "{said}");
}

/// What `hil tune list` shows of the exported FMU: its three tunable parameters with their units
/// and declared ranges, their values the start values, and a change taken at the next step.
#[test]
fn its_tunable_parameters_carry_their_units_and_ranges_into_live_tuning() {
    use controller::ControlLaw;
    let dir = scratch("fmu-export-tune");
    let fmu = dir.join("adaptive.fmu");
    assert_eq!(export(&fmu, &["--gain", "0.4"]).0, 0);
    let src = controller::fmu::FmuSource { fmu: &fmu, map: None, params: &[], unpack_in: &dir };
    let mut law = controller::fmu::FmuLaw::load(&src).unwrap();
    let specs: Vec<_> = law.parameters().iter().map(|p| (p.name, p.unit, p.range.bounds())).collect();
    assert_eq!(
        specs,
        [("gain", "1", (0.0, 1.0)), ("identification", "1", (0.0, 1.0)), ("mean_torque_nm", "N.m", (-2.1, 2.1))]
    );
    assert_eq!(law.parameter("gain"), Some(0.4));
    law.set_parameter("gain", 0.5);
    assert_eq!(law.parameter("gain"), Some(0.5));
}
