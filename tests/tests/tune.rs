//! Live tuning (issue #25): `hil tune` lists the parameters of a running loop, the controller's
//! and the plant's, changes one with the tick it took effect at, in its owner's summary, the
//! recording and viz; a value out of range or an unknown name is one line, exit 2, and changes
//! nothing; in lock-step a change at a named tick repeats bit for bit, and a smaller gain
//! converges slower.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::path::Path;
use std::time::Duration;

use common::*;

fn tune(ns: &str, args: &[&str]) -> (i32, String) {
    hil(&[&["tune", "--namespace", ns], args].concat())
}

/// The tick of `gain = V (was W) from tick N (controller)`.
fn tick_of(line: &str) -> u64 {
    let after = line.split("from tick ").nth(1).unwrap_or_else(|| panic!("no tick in {line}"));
    after.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn a_gain_changed_during_a_run_is_answered_with_its_tick_and_listed_in_the_summary() {
    let _turn = one_at_a_time();
    let (dir, ns) = (scratch("tune-live"), namespace("tune-live"));
    let python = python(); // installed before the run: a pip install takes seconds
    let run = dir.join("run");
    let rec = run.join("rec.mcap");
    let args = [
        "run",
        "--duration-s",
        "6",
        "--rate-hz",
        "1000",
        "--wait",
        "block",
        "--viz",
        "save",
        "--record",
        rec.to_str().unwrap(),
    ];
    let mut hil_run = spawn(
        "hil",
        &[&args[..], &["--namespace", &ns, "--out", run.to_str().unwrap()]].concat(),
        &dir.join("hil.log"),
    );
    wait_for_text(&run.join("plant.log"), ": running", 0, Duration::from_secs(30));
    let (code, list) = tune(&ns, &["list"]);
    assert_eq!(code, 0, "{list}");
    let gain = list.lines().find(|l| l.contains(" gain ")).unwrap_or_else(|| panic!("{list}"));
    let fields: Vec<&str> = gain.split_whitespace().collect();
    assert_eq!(fields, ["controller", "gain", "0.7", "1", "(0,", "1]"], "{list}");
    assert!(list.contains("identification"), "{list}");
    let (code, first) = tune(&ns, &["set", "gain=0.3"]);
    assert_eq!(code, 0, "{first}");
    assert!(first.starts_with("gain = 0.3 (was 0.7) from tick "), "{first}");
    plant_listed(&list);
    let (code, excitation) = tune(&ns, &["set", "freq-hz=22", "safe-torque-nm=0.5"]);
    assert_eq!(code, 0, "{excitation}");
    let plant_ticks: Vec<u64> = excitation.lines().map(tick_of).collect();
    assert!(excitation.starts_with("freq-hz = 22 (was 20) from tick "), "{excitation}");
    std::thread::sleep(Duration::from_millis(500));
    // Refused with one line, exit 2, and nothing sent: not the unknown name, nor the good
    // change beside it.
    for (bad, says) in [
        (&["set", "gain=1.5"][..], "gain = 1.5: must be within (0, 1]; nothing changed"),
        (
            &["set", "identification=0.2", "nope=1"][..],
            "no parameter `nope` in this loop (it has: gain, identification, mean-torque-nm, freq-hz, amplitude-mm, safe-torque-nm)",
        ),
    ] {
        let (code, text) = tune(&ns, bad);
        assert_eq!((code, text.lines().count()), (2, 1), "{text}");
        assert!(text.contains(says), "{text}");
    }
    python_tunes_the_same(&python, &ns);
    let (code, got) = tune(&ns, &["get", "gain", "identification"]);
    assert_eq!((code, got.as_str()), (0, "gain = 0.3 1 (controller)\nidentification = 0.5 1 (controller)\n"));
    let (code, second) = tune(&ns, &["set", "gain=0.7"]);
    assert_eq!(code, 0, "{second}");
    assert!(second.starts_with("gain = 0.7 (was 0.3) from tick "), "{second}");
    assert_eq!(hil_run.wait().unwrap().code(), Some(0));
    let said = std::fs::read_to_string(dir.join("hil.log")).unwrap();
    assert!(said.contains(&format!("namespace {ns}: its parameters change live with `hil tune")), "{said}");
    let summary = json(&run.join("summary.json"));
    let c = &summary["controller"];
    let changes = serde_json::json!([
        {"name": "gain", "value": 0.3, "previous": 0.7, "tick": tick_of(&first), "at_tick": null},
        {"name": "gain", "value": 0.7, "previous": 0.3, "tick": tick_of(&second), "at_tick": null},
    ]);
    assert_eq!(c["parameter_changes"], changes, "{c}");
    assert_eq!((c["parameter_requests_refused"].as_u64(), c["parameter_replies_lost"].as_u64()), (Some(0), Some(0)));
    // In order, within the run (how many ticks apart is the host's timing, not asserted).
    assert!(tick_of(&first) < tick_of(&second) && tick_of(&second) < 6000, "{first}{second}");
    let (gains, others) = recorded_changes(&rec);
    assert_eq!(gains, [(tick_of(&first), 0.3, Some(0.7)), (tick_of(&second), 0.7, Some(0.3))]);
    let plant = |name: &str| (name.to_string(), Some("plant".to_string()));
    assert_eq!(others, [plant("freq-hz"), plant("safe-torque-nm")]);
    plant_followed(&run, &summary["plant"], &plant_ticks);
    assert_eq!(summary["viz"]["parameter_changes"], 4, "{}", summary["viz"]);
}

/// The plant's rows of `hil tune list` at 1 kHz: each with its unit and the range of its flag.
fn plant_listed(list: &str) {
    let rows: Vec<Vec<&str>> =
        list.lines().filter(|l| l.starts_with("plant ")).map(|l| l.split_whitespace().collect()).collect();
    assert_eq!(rows[0], ["plant", "freq-hz", "20", "Hz", "[0.001,", "500)"], "{list}");
    assert_eq!(rows[1], ["plant", "amplitude-mm", "0.18", "mm", "[0,", "5]"], "{list}");
    assert_eq!((rows[2][1], &rows[2][3..]), ("safe-torque-nm", &["N*m", "[-18,", "18]"][..]), "{list}");
}

/// The plant's summary `p` lists the changes `freq-hz=22 safe-torque-nm=0.5` at their `ticks`,
/// and the run's period table follows the frequency from the first.
fn plant_followed(run: &Path, p: &serde_json::Value, ticks: &[u64]) {
    assert_eq!(p["parameter_changes"][0]["name"], "freq-hz", "{p}");
    assert_eq!(p["parameter_changes"][0]["tick"], ticks[0], "{p}");
    assert_eq!(p["parameter_changes"][1]["value"], 0.5, "{p}");
    assert_eq!(p["parameter_changes"][1]["tick"], ticks[1], "{p}");
    assert_eq!(p["parameter_requests_refused"], 0, "{p}");
    // The period table follows the excitation from the change's tick (1 kHz: a tick a ms).
    let periods = std::fs::read_to_string(run.join("periods.csv")).unwrap();
    let change_s = ticks[0] as f64 * 1e-3;
    // A period is measured in whole ticks (at 22 Hz: 45 or 46 of them), their mean closely.
    let (mut before, mut after) = (Vec::new(), Vec::new());
    for row in periods.lines().skip(1) {
        let v: Vec<f64> = row.split(',').take(2).map(|v| v.parse().unwrap()).collect();
        let (end_s, freq_hz) = (v[0], v[1]);
        if end_s < change_s {
            before.push(freq_hz);
        } else if end_s > change_s + 0.1 {
            after.push(freq_hz);
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(before.iter().all(|f| (f - 20.0).abs() < 0.6) && (mean(&before) - 20.0).abs() < 0.1, "{periods}");
    assert!(after.iter().all(|f| (f - 22.0).abs() < 0.6) && (mean(&after) - 22.0).abs() < 0.1, "{periods}");
}

/// The bench's tune() from Python, through `hil tune --json`: the parameters listed, and a
/// value out of range refused with status 2.
fn python_tunes_the_same(python: &Path, ns: &str) {
    let script = r#"
import sys
from resonant_eha import bench
ns, hil = sys.argv[1], sys.argv[2]
listed = bench.tune(ns, hil=hil)
print([(p.owner, p.name, p.value, p.range) for p in listed if p.owner == "controller"])
print([(p.name, p.value, p.unit) for p in listed if p.owner == "plant"])
try:
    bench.tune(ns, set={"gain": 2.0}, hil=hil)
except bench.BenchError as e:
    print(e.status, e)
"#;
    let out = std::process::Command::new(python)
        .arg("-c")
        .arg(script)
        .args([ns, bin("hil").to_str().unwrap()])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    let mut lines = said.lines();
    assert_eq!(
        lines.next(),
        Some(
            "[('controller', 'gain', 0.3, '(0, 1]'), ('controller', 'identification', 0.5, '[0, 1]'), ('controller', 'mean-torque-nm', 1.0, '(-2.1, 2.1)')]"
        ),
        "{said}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        lines.next(),
        Some("[('freq-hz', 22.0, 'Hz'), ('amplitude-mm', 0.18, 'mm'), ('safe-torque-nm', 0.5, 'N*m')]")
    );
    assert_eq!(lines.next(), Some("2 hil: error: gain = 2: must be within (0, 1]; nothing changed"), "{said}");
}

/// A change of the gain: tick, value and previous value.
type Gain = (u64, f64, Option<f64>);
/// A parameter's name and the owner its change was announced by.
type Owned = (String, Option<String>);

/// The `parameter_changed` events of a recording: tick, value and previous value of `gain`
/// (each announced by the controller); and the owners of the other changes.
fn recorded_changes(rec: &Path) -> (Vec<Gain>, Vec<Owned>) {
    let (mut gains, mut others) = (Vec::new(), Vec::new());
    for e in hil::recording::Recording::read(rec).unwrap().events {
        if let bridge_runtime::recording::EventKind::ParameterChanged { name, value, previous, owner } = e.kind {
            if name == "gain" {
                assert_eq!(owner.as_deref(), Some("controller"));
                gains.push((e.tick, value, previous));
            } else {
                others.push((name, owner));
            }
        }
    }
    (gains, others)
}

/// A lock-step run of 4 s at 1 kHz whose controller, started first, takes `set` (if any) before
/// the plant starts; the plant's summary.
fn lockstep_tuned(dir: &Path, ns: &str, set: Option<&str>) -> serde_json::Value {
    std::fs::create_dir_all(dir).unwrap();
    let summary = dir.join("controller.json");
    let args = format!("run --namespace {ns} --mode adaptive --on-plant-end exit --summary {}", summary.display());
    let mut controller = spawn("controller", &args.split_whitespace().collect::<Vec<_>>(), &dir.join("c.log"));
    wait_for_text(&dir.join("c.log"), "waiting for a plant", 0, Duration::from_secs(20));
    // The change waits in the controller for its tick; hil tune waits for the answer.
    let tuner = set.map(|s| {
        let args = ["tune", "--namespace", ns, "--timeout-s", "30", "set", s, "--at-tick", "100"];
        spawn("hil", &args, &dir.join("tune.log"))
    });
    if tuner.is_some() {
        std::thread::sleep(Duration::from_millis(300));
    }
    let plant_json = dir.join("plant.json");
    let args =
        format!("run --namespace {ns} --lockstep --duration-s 4 --rate-hz 1000 --summary {}", plant_json.display());
    let mut plant = spawn("plant", &args.split_whitespace().collect::<Vec<_>>(), &dir.join("p.log"));
    assert_eq!(plant.wait().unwrap().code(), Some(0));
    assert_eq!(controller.wait().unwrap().code(), Some(0));
    if let Some(mut t) = tuner {
        assert_eq!(t.wait().unwrap().code(), Some(0));
        let said = std::fs::read_to_string(dir.join("tune.log")).unwrap();
        assert!(said.contains("from tick 100 (controller)"), "{said}");
        let c = json(&summary);
        assert_eq!(c["parameter_changes"][0]["tick"], 100, "{c}");
        assert_eq!(c["parameter_changes"][0]["at_tick"], 100, "{c}");
    }
    json(&plant_json)
}

#[test]
fn a_change_at_a_named_tick_repeats_bit_for_bit_in_lock_step() {
    let _turn = one_at_a_time();
    let dir = scratch("tune-lockstep");
    let ns = namespace("tune-ls");
    let untuned = lockstep_tuned(&dir.join("untuned"), &ns, None);
    let a = lockstep_tuned(&dir.join("a"), &ns, Some("gain=0.1"));
    let b = lockstep_tuned(&dir.join("b"), &ns, Some("gain=0.1"));
    assert_eq!(a["channels_digest"], b["channels_digest"], "two tuned runs differ");
    assert_ne!(a["channels_digest"], untuned["channels_digest"], "the change changed nothing");
    // A tenth of the gain from tick 100: the fundamental is still far from cancelled.
    let reduction = |s: &serde_json::Value| s["force"]["fundamental_reduction"].as_f64().unwrap();
    assert!(reduction(&a) * 10.0 < reduction(&untuned), "{} against {}", reduction(&a), reduction(&untuned));
}

/// A lock-step run of 2 s at 1 kHz whose plant, started first, takes `set` (if any) for tick
/// 500 while it waits for its controller; its summary.
fn lockstep_plant_tuned(dir: &Path, ns: &str, set: Option<&str>) -> serde_json::Value {
    std::fs::create_dir_all(dir).unwrap();
    let plant_json = dir.join("plant.json");
    let args =
        format!("run --namespace {ns} --lockstep --duration-s 2 --rate-hz 1000 --summary {}", plant_json.display());
    let mut plant = spawn("plant", &args.split_whitespace().collect::<Vec<_>>(), &dir.join("p.log"));
    wait_for_text(&dir.join("p.log"), "waiting for a controller", 0, Duration::from_secs(20));
    // The waiting plant answers at once: its parameters are listed before its first tick.
    let (code, list) = tune(ns, &["list"]);
    assert!(code == 0 && list.contains("plant       freq-hz"), "{list}");
    let tuner = set.map(|s| {
        let args = ["tune", "--namespace", ns, "--timeout-s", "30", "set", s, "--at-tick", "500"];
        spawn("hil", &args, &dir.join("tune.log"))
    });
    if tuner.is_some() {
        std::thread::sleep(Duration::from_millis(300));
    }
    let args = format!("run --namespace {ns} --mode adaptive --on-plant-end exit");
    let mut controller = spawn("controller", &args.split_whitespace().collect::<Vec<_>>(), &dir.join("c.log"));
    assert_eq!(plant.wait().unwrap().code(), Some(0));
    assert_eq!(controller.wait().unwrap().code(), Some(0));
    let p = json(&plant_json);
    if let Some(mut t) = tuner {
        assert_eq!(t.wait().unwrap().code(), Some(0));
        let said = std::fs::read_to_string(dir.join("tune.log")).unwrap();
        assert!(said.contains("from tick 500 (plant)"), "{said}");
        assert_eq!(
            (&p["parameter_changes"][0]["tick"], &p["parameter_changes"][0]["at_tick"]),
            (&500.into(), &500.into())
        );
    }
    p
}

#[test]
fn the_plants_excitation_changed_at_a_named_tick_repeats_bit_for_bit_in_lock_step() {
    let _turn = one_at_a_time();
    let (dir, ns) = (scratch("tune-plant-ls"), namespace("tune-pls"));
    let untuned = lockstep_plant_tuned(&dir.join("untuned"), &ns, None);
    let a = lockstep_plant_tuned(&dir.join("a"), &ns, Some("freq-hz=23"));
    let b = lockstep_plant_tuned(&dir.join("b"), &ns, Some("freq-hz=23"));
    assert_eq!(a["channels_digest"], b["channels_digest"], "two tuned runs differ");
    assert_ne!(a["channels_digest"], untuned["channels_digest"], "the change changed nothing");
    // The force is measured at the frequency of the run's end.
    assert_eq!((untuned["force"]["freq_hz"].as_f64(), a["force"]["freq_hz"].as_f64()), (Some(20.0), Some(23.0)));
}

#[test]
fn a_frequency_raised_far_during_a_run_keeps_every_period() {
    let _turn = one_at_a_time();
    let (dir, ns) = (scratch("tune-plant-far"), namespace("tune-pfar"));
    // 20 Hz for 0.5 s, then 400 Hz for 1.5 s: 10 periods, then 600.
    let p = lockstep_plant_tuned(&dir, &ns, Some("freq-hz=400"));
    assert_eq!(p["periods_dropped"], 0, "{p}");
    assert!(p["periods_recorded"].as_u64().unwrap() >= 600, "{p}");
}

#[test]
fn a_scenarios_set_event_takes_the_same_service_and_says_its_tick() {
    let _turn = one_at_a_time();
    let dir = scratch("tune-scenario");
    let file = dir.join("slower.toml");
    let scenario = "name = \"slower\"\nrealtime = true\n[run]\nduration_s = 4.0\nrate_hz = 1000\nwait = \"block\"\n\
        [[event]]\nname = \"slower\"\nat_s = 2.0\naction = \"set\"\ntarget = \"controller\"\nparameter = \"gain\"\nvalue = 0.3\n\
        [[expect]]\nname = \"books\"\ncheck = \"accounted\"\n";
    std::fs::write(&file, scenario).unwrap();
    let (json_path, out) = (dir.join("r.json"), dir.join("runs"));
    let (code, text) =
        hil(&["test", file.to_str().unwrap(), "--json", json_path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let report = json(&json_path);
    let event = &report["scenarios"][0]["events"][0];
    let tick = event["tick"].as_u64().unwrap_or_else(|| panic!("{event}"));
    // Within the run; the exact tick is the host's timing, the controller's summary says it.
    assert!(tick > 0 && tick < 4000, "{event}");
    let sim_time_s = event["sim_time_s"].as_f64().unwrap();
    assert!((sim_time_s - tick as f64 * 1e-3).abs() < 1e-9, "{event}");
    let controller = json(&out.join("01-slower").join("controller.json"));
    let change = &controller["parameter_changes"][0];
    assert_eq!(
        (change["name"].as_str(), change["value"].as_f64(), change["tick"].as_u64()),
        (Some("gain"), Some(0.3), Some(tick))
    );
}

#[test]
fn a_lock_step_scenarios_set_is_taken_at_its_tick_and_repeats_bit_for_bit() {
    let _turn = one_at_a_time();
    let dir = scratch("tune-scenario-ls");
    let file = dir.join("slower-ls.toml");
    let scenario = "name = \"slower in lock-step\"\n[run]\nduration_s = 3.0\nrate_hz = 1000\n\
        [[event]]\nname = \"slower\"\nat_s = 1.5\naction = \"set\"\ntarget = \"controller\"\nparameter = \"gain\"\nvalue = 0.1\n\
        [[expect]]\nname = \"books\"\ncheck = \"accounted\"\n";
    std::fs::write(&file, scenario).unwrap();
    let run = |tag: &str| {
        let (json_path, out) = (dir.join(format!("{tag}.json")), dir.join(tag));
        let args =
            ["test", file.to_str().unwrap(), "--json", json_path.to_str().unwrap(), "--out", out.to_str().unwrap()];
        let (code, text) = hil(&args);
        assert_eq!(code, 0, "{text}");
        let event = json(&json_path)["scenarios"][0]["events"][0].clone();
        let summary = json(&out.join("01-slower-ls").join("summary.json"));
        (event, summary["plant"]["channels_digest"].clone(), summary["controller"]["parameter_changes"].clone())
    };
    let (event, digest, changes) = run("a");
    assert_eq!((event["tick"].as_u64(), event["sim_time_s"].as_f64()), (Some(1500), Some(1.5)), "{event}");
    assert_eq!(changes[0]["tick"], 1500, "{changes}");
    assert_eq!(changes[0]["at_tick"], 1500, "{changes}");
    let (_, again, _) = run("b");
    assert_eq!(digest, again, "two lock-step runs of the same scenario differ");
}

/// `python sine_controller.py`'s commands: (answers_seq, demand) of its record file.
fn python_commands(record: &Path) -> Vec<(u64, f64)> {
    let text = std::fs::read_to_string(record).unwrap();
    let parse = |l: &str| -> Option<(u64, f64)> {
        let (seq, demand) = l.split_once(',')?;
        Some((seq.parse().ok()?, demand.parse().ok()?))
    };
    text.lines().filter(|l| !l.starts_with("S,")).map(|l| parse(l).unwrap_or_else(|| panic!("{l}"))).collect()
}

#[test]
fn a_python_controllers_parameters_change_through_the_same_service() {
    let _turn = one_at_a_time();
    let (dir, ns) = (scratch("tune-python"), namespace("tune-py"));
    let example = repo().join("controller/python/examples/sine_controller.py");
    let record = dir.join("record.csv");
    let cmd = format!("{} {} --record {}", python().display(), example.display(), record.display());
    let run = dir.join("run");
    let args = ["run", "--rate-hz", "1000", "--duration-s", "4", "--wait", "block", "--viz", "none"];
    let mcap = dir.join("run.mcap");
    let out = ["--namespace", &ns, "--out", run.to_str().unwrap(), "--record", mcap.to_str().unwrap()];
    let all = [&args[..], &["--controller-cmd", &cmd], &out[..]].concat();
    let mut hil_run = spawn("hil", &all, &dir.join("hil.log"));
    wait_for_text(&run.join("plant.log"), ": running", 0, Duration::from_secs(30));
    let (code, list) = tune(&ns, &["list"]);
    assert_eq!(code, 0, "{list}");
    let row = list.lines().find(|l| l.contains("torque-amplitude-nm")).unwrap_or_else(|| panic!("{list}"));
    let fields: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(fields, ["controller", "torque-amplitude-nm", "0.5", "N*m", "[0,", "18]"], "{list}");
    let (code, text) = tune(&ns, &["set", "mean-torque-nm=30"]);
    assert_eq!(
        (code, text.trim_end()),
        (2, "hil: error: mean-torque-nm = 30: must be within [-18, 18]; nothing changed")
    );
    let (code, set) = tune(&ns, &["set", "torque-amplitude-nm=0.2"]);
    assert_eq!(code, 0, "{set}");
    let tick = tick_of(&set);
    assert_eq!(hil_run.wait().unwrap().code(), Some(0));
    let c = json(&run.join("summary.json"))["controller"].clone();
    let change = serde_json::json!([{"name": "torque-amplitude-nm", "value": 0.2, "previous": 0.5, "tick": tick, "at_tick": null}]);
    assert_eq!((&c["parameter_changes"], &c["parameter_requests_refused"]), (&change, &0.into()), "{c}");
    // Recorded as the Python runner announced it: the controller's.
    let owned = ("torque-amplitude-nm".to_string(), Some("controller".to_string()));
    assert_eq!(recorded_changes(&mcap).1, [owned]);
    // Each command from the change's sample on has the new amplitude around T0 = 1 N*m.
    let commands = python_commands(&record);
    let swing = |from: u64, to: u64| {
        commands.iter().filter(|(s, _)| (from..to).contains(s)).map(|(_, d)| (d - 1.0).abs()).fold(0.0, f64::max)
    };
    assert!(
        swing(0, tick) > 0.4 && swing(tick, u64::MAX) <= 0.2 + 1e-12,
        "{} then {}",
        swing(0, tick),
        swing(tick, u64::MAX)
    );
}
