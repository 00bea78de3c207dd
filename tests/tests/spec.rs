//! One typed spec of a run (issue #20): `hil run --print-spec` prints what the flags say as
//! TOML, `hil run --spec F.toml` runs it (the flags beside it override its keys), and the run's
//! `summary.json` carries the spec it ran; a spec is checked as the flags are.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use common::*;

/// The tests take turns: two runs side by side are four spinning processes on a small machine's
/// two cores, where a lock-step handoff waits for a scheduler slice.
fn alone() -> std::sync::MutexGuard<'static, ()> {
    static MACHINE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    MACHINE.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The flags of a short lock-step run of ours, not our defaults (a mode, a gain, faults).
const FLAGS: [&str; 12] = [
    "run",
    "--lockstep",
    "--duration-s",
    "1",
    "--viz",
    "none",
    "--gain",
    "0.5",
    "--fault-drop",
    "0.01",
    "--fault-seed",
    "3",
];

#[test]
fn a_printed_spec_runs_the_same_run_bit_for_bit() {
    let _alone = alone();
    let dir = scratch("spec-same");
    let by_flags = dir.join("flags");
    let (code, text) = hil(&[&FLAGS[..], &["--out", by_flags.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{text}");
    let (code, printed) = hil(&[&FLAGS[..], &["--print-spec"]].concat());
    assert_eq!(code, 0, "{printed}");
    assert!(printed.contains("gain = 0.5") && printed.contains("[controller]"), "{printed}");
    let spec = dir.join("s.toml");
    std::fs::write(&spec, &printed).unwrap();
    let by_spec = dir.join("spec");
    let (code, text) = hil(&["run", "--spec", spec.to_str().unwrap(), "--out", by_spec.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let (a, b) = (json(&by_flags.join("summary.json")), json(&by_spec.join("summary.json")));
    assert_eq!(a["lockstep_identical"], true, "{a}");
    assert_eq!(a["plant"]["channels_digest"], b["plant"]["channels_digest"], "the same run, bit for bit");
    assert_eq!(a["plant"]["faults"]["command"], b["plant"]["faults"]["command"]);
    // Each summary carries the spec it ran: the same but for the folder.
    let (mut sa, mut sb) = (a["spec"].clone(), b["spec"].clone());
    assert_eq!(sa["controller"]["gain"], 0.5, "{sa}");
    sa["out"] = serde_json::Value::Null;
    sb["out"] = serde_json::Value::Null;
    assert_eq!(sa, sb);
}

#[test]
fn a_flag_beside_a_spec_overrides_its_key_and_a_key_left_out_takes_its_default() {
    let _alone = alone();
    let dir = scratch("spec-override");
    let spec = dir.join("s.toml");
    // A partial spec: what it leaves out is the flags' default (3 s, 10 kHz, ...).
    std::fs::write(&spec, "lockstep = true\nduration_s = 1.0\nviz = \"none\"\n[controller]\nmode = \"passive\"\n")
        .unwrap();
    let out = dir.join("run");
    let (code, text) =
        hil(&["run", "--spec", spec.to_str().unwrap(), "--duration-s", "0.5", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let s = json(&out.join("summary.json"));
    assert_eq!(s["cycles"], 5000, "--duration-s 0.5 at the default 10 kHz");
    assert_eq!(s["spec"]["duration_s"], 0.5);
    assert_eq!(s["controller"]["mode"], "passive", "{}", s["controller"]);
}

#[test]
fn an_unknown_key_or_a_value_out_of_range_in_a_spec_is_one_line_naming_it() {
    let _alone = alone();
    let dir = scratch("spec-bad");
    let spec = dir.join("bad.toml");
    for (text, named) in [
        ("duration_s = 1.0\ndurattion_s = 2.0\n", "durattion_s"),
        ("[controller]\ngian = 0.5\n", "gian"),
        ("[placement]\nplant_cpuu = 1\n", "plant_cpuu"),
        ("rate_hz = 999.0\n", "--rate-hz"),
        ("[controller]\ngain = 1.5\n", "--gain"),
        ("duration_s = \"long\"\n", "duration_s"),
        // The excitation's keys, flattened in from `plant run`'s flags, are named as the others.
        ("freq_hz = \"fast\"\n", "`freq_hz`"),
        ("amplitude_mm = 0.0\n", "--amplitude-mm"),
        ("lockstep = \n", "bad.toml:1"),
    ] {
        std::fs::write(&spec, text).unwrap();
        let (code, out) = hil(&["run", "--spec", spec.to_str().unwrap(), "--viz", "none"]);
        assert_eq!(code, 2, "{text}: {out}");
        assert!(out.contains(named) && out.trim().lines().count() == 1, "{text}: {out}");
    }
    let (code, out) = hil(&["run", "--spec", dir.join("none.toml").to_str().unwrap()]);
    assert!(code == 2 && out.trim().lines().count() == 1 && out.contains("none.toml"), "{out}");
}

/// The top-level keys of `file` against its schema: every key written is the schema's, every
/// key the schema requires is written.
fn agrees(file: &std::path::Path, schema: &std::path::Path) {
    let (v, s) = (json(file), json(schema));
    let written: Vec<&String> = v.as_object().unwrap().keys().collect();
    let known = s["properties"].as_object().unwrap();
    let unknown: Vec<&&String> = written.iter().filter(|k| !known.contains_key(k.as_str())).collect();
    assert!(unknown.is_empty(), "{}: keys not in {}: {unknown:?}", file.display(), schema.display());
    for r in s["required"].as_array().into_iter().flatten() {
        assert!(v.get(r.as_str().unwrap()).is_some(), "{}: required {r} missing", file.display());
    }
}

#[test]
fn the_files_a_run_writes_agree_with_the_schemas_hil_schema_writes() {
    let _alone = alone();
    let dir = scratch("spec-schema");
    let schemas = dir.join("schemas");
    let (code, text) = hil(&["schema", "--out", schemas.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let run = dir.join("run");
    let (code, text) = hil(&["run", "--lockstep", "--duration-s", "0.5", "--out", run.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    for name in ["summary", "plant", "controller", "viz"] {
        agrees(&run.join(format!("{name}.json")), &schemas.join(format!("{name}.schema.json")));
    }
    let stress = dir.join("stress");
    let (code, text) = hil(&["stress", "--rates", "1000", "--duration-s", "0.5", "--out", stress.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    agrees(&stress.join("stress.json"), &schemas.join("stress.schema.json"));
    let spec = json(&schemas.join("run-spec.schema.json"));
    assert!(spec["properties"]["controller"].is_object() && spec["additionalProperties"] == false, "{spec}");
}
