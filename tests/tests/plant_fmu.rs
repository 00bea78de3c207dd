//! The rig as an FMU (`plant export-fmu`): FMPy, an independent FMI implementation, validates
//! it, and simulated by FMPy it gives `plant simulate`'s force figures (the same model behind
//! both): at the paper's passive point, at another point with every number of the parameter
//! file changed (baked in by the export, and set as FMU parameters), at a step ten times the
//! plant's tick, and with the test machine driven through the position input. A NaN input, a
//! parameter out of range and an unknown excitation are errors the importer is told of, not
//! crashes. The script is `fmpy/plant_fmu.py`.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::path::Path;
use std::process::Command;

use common::*;

/// `plant ARGS`: its exit code and output.
fn plant(args: &[&str]) -> (i32, String) {
    let o = Command::new(bin("plant")).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    (o.status.code().unwrap_or(-1), text)
}

/// `plant simulate` at 1 N·m: the load-cell force's RMS about its mean.
fn simulated_rms(dir: &Path, name: &str, args: &[&str]) -> f64 {
    let out = dir.join(format!("{name}.json"));
    let fixed = ["simulate", "--mean-torque-nm", "1", "--settle-s", "1.5", "--measure-s", "1", "--json"];
    let (code, text) = plant(&[&fixed[..], &[out.to_str().unwrap()], args].concat());
    assert_eq!(code, 0, "{text}");
    json(&out)["net_force_rms_n"].as_f64().unwrap()
}

/// Table 3 with every number changed, each by a share of its own: as a parameter file, and as
/// the FMU's parameters (`section.key` = value).
fn changed_set() -> (String, serde_json::Map<String, serde_json::Value>) {
    let table: toml::Table = toml::from_str(&plant::Params::table3().to_toml()).unwrap();
    let (mut file, mut fmu) = (toml::Table::new(), serde_json::Map::new());
    let mut i = 1.0;
    for (section, fields) in table {
        let mut changed = toml::Table::new();
        for (key, value) in fields.as_table().unwrap() {
            let value = match value {
                toml::Value::Float(f) => {
                    i += 1.0;
                    let v = f * (1.0 + 0.003 * i);
                    fmu.insert(format!("{section}.{key}"), serde_json::json!(v));
                    toml::Value::Float(v)
                }
                other => other.clone(),
            };
            changed.insert(key.clone(), value);
        }
        file.insert(section, toml::Value::Table(changed));
    }
    (toml::to_string(&file).unwrap(), fmu)
}

fn script() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmpy/plant_fmu.py")
}

#[test]
fn fmpy_validates_the_plant_fmu_and_simulates_it_as_plant_simulate_does() {
    let dir = scratch("plant-fmu");
    let (fmu, baked) = (dir.join("plant.fmu"), dir.join("baked.fmu"));
    let (code, text) = plant(&["export-fmu", fmu.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let (file, fmu_params) = changed_set();
    let config = dir.join("changed.toml");
    std::fs::write(&config, file).unwrap();
    let (code, text) = plant(&["export-fmu", baked.to_str().unwrap(), "--config", config.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let params = dir.join("changed.json");
    std::fs::write(&params, serde_json::Value::Object(fmu_params).to_string()).unwrap();

    let figures = dir.join("fmpy.json");
    let o = Command::new(fmpy()).arg(script()).arg("check").args([&fmu, &baked, &params, &figures]).output().unwrap();
    let said = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "FMPy: {said}");
    let f = json(&figures);
    let got = |k: &str| f[k].as_f64().unwrap_or_else(|| panic!("{k} not in {f}"));

    let paper = simulated_rms(&dir, "paper", &["--freq-hz", "20", "--amplitude-mm", "0.18"]);
    let second = ["--freq-hz", "25", "--amplitude-mm", "0.12", "--config", config.to_str().unwrap()];
    let second = simulated_rms(&dir, "second", &second);
    // The same model, the same steps: the same numbers.
    let same = |fmu: f64, ours: f64, what: &str| {
        assert!((fmu - ours).abs() <= 1e-9 * ours, "{what}: FMU {fmu} N, plant simulate {ours} N");
    };
    same(got("paper_point"), paper, "the paper's point");
    same(got("second_point_baked"), second, "the changed set, baked in");
    same(got("second_point_set"), second, "the changed set, as parameters");
    // Within 0.5 %: FMPy's own simulation (its steps differ from 0.1 ms in the last bits), a
    // step ten times the tick (the same substeps), and the test machine driven through the
    // input (held to first order between communication points).
    let near = |fmu: f64, what: &str| {
        assert!((fmu - paper).abs() <= 5e-3 * paper, "{what}: FMU {fmu} N, plant simulate {paper} N");
    };
    near(got("paper_point_simulate_fmu"), "FMPy's simulate_fmu");
    near(got("paper_point_step_10x"), "a step of 1 ms");
    near(got("paper_point_position_input"), "the position input");
}

#[test]
fn a_nan_input_a_parameter_out_of_range_and_an_unknown_excitation_are_errors() {
    let dir = scratch("plant-fmu-errors");
    let fmu = dir.join("plant.fmu");
    let (code, text) = plant(&["export-fmu", fmu.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let o = Command::new(fmpy()).arg(script()).arg("errors").arg(&fmu).output().unwrap();
    let said = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "FMPy: {said}");
    // Each an error status, and the FMU's logged message naming what was wrong.
    for case in ["nan_input error", "area_out_of_range error", "unknown_excitation error"] {
        assert!(said.contains(case), "{case}: {said}");
    }
    for logged in [
        "doStep: torque_demand_nm = NaN: must be finite",
        "parameter `cylinder.area_m2` must be positive and finite, got -1",
        r#"excitation = "square": must be "sine" or "input""#,
    ] {
        assert!(said.contains(logged), "{logged}: {said}");
    }
    // The seed of an FMU is a UInt32: a larger one is bad input, named.
    let big = dir.join("big-seed.toml");
    std::fs::write(&big, "[sensors]\nseed = 4294967296\n").unwrap();
    let (code, text) = plant(&["export-fmu", dir.join("x.fmu").to_str().unwrap(), "--config", big.to_str().unwrap()]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("sensors.seed"), "{text}");
}
