//! Full-rate recordings (issue #22) with the real processes: every sample and command of a
//! lock-step run in the MCAP file, read back bit-exact by PyPI's `mcap` and
//! `mcap-ros2-support` (which know nothing of our code), the run's spec and summary attached;
//! and a recording cut by `kill -9` readable up to its last chunk.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use common::*;

/// Python's readers, installed once into the test venv.
fn python_with_mcap() -> std::path::PathBuf {
    let python = python();
    let out = Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "mcap==1.6.0", "mcap-ros2-support==0.6.0"])
        .output()
        .unwrap();
    assert!(out.status.success(), "pip install mcap: {}", String::from_utf8_lossy(&out.stderr));
    python
}

/// pandas, with pyarrow for its Parquet reader, in the test venv.
fn python_with_pandas() -> std::path::PathBuf {
    let python = python();
    let out = Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "pandas==2.2.3", "pyarrow==22.0.0"])
        .output()
        .unwrap();
    assert!(out.status.success(), "pip install pandas: {}", String::from_utf8_lossy(&out.stderr));
    python
}

/// Reads `hil inspect`'s Parquet and CSV of one window with pandas, checks that they are the
/// same table to the bit, and prints its rows, first and last numbers and column types.
const PANDAS: &str = r#"
import json, sys
import pandas as pd
p = pd.read_parquet(sys.argv[1])
c = pd.read_csv(sys.argv[2], float_precision="round_trip")
assert list(p.columns) == list(c.columns), (list(p.columns), list(c.columns))
pd.testing.assert_frame_equal(p, c, check_dtype=False, check_exact=True)
print(json.dumps({"rows": len(p), "seq": [int(p.seq.iloc[0]), int(p.seq.iloc[-1])],
                  "dtypes": {k: str(v) for k, v in p.dtypes.items()}}))
"#;

/// Reads a recording with `mcap` and `mcap-ros2-support`; each sample and command decoded by
/// the ROS 2 decoder is compared, field by field and bit for bit, with its bytes read as the
/// package's ctypes mirror of the Rust types. Prints counts, gaps and attachments.
const READ: &str = r#"
import json, struct, sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import resonant_eha
from resonant_eha.sample import Channels

def same(a, b):
    return struct.pack("<d", a) == struct.pack("<d", b) if isinstance(a, float) else a == b

def compare(decoded, raw, name):
    for field, _ in type(raw)._fields_:
        mine = getattr(raw, field)
        theirs = getattr(decoded, field)
        if isinstance(mine, Channels):
            compare(theirs, mine, name + "." + field)
        elif not same(theirs, mine):
            sys.exit(f"{name}.{field}: ros2 {theirs!r} != bytes {mine!r}")

counts, last, gaps, decoders, kinds = {}, {}, 0, {}, set()
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    for schema, channel, message in reader.iter_messages():
        topic = channel.topic.split("/")[-1]
        counts[topic] = counts.get(topic, 0) + 1
        if channel.message_encoding == "json":
            kinds.add(json.loads(message.data)["event"])
            continue
        if channel.id not in decoders:
            decoders[channel.id] = DecoderFactory().decoder_for(channel.message_encoding, schema)
        decoded = decoders[channel.id](message.data)
        if topic == "sensor":
            raw = resonant_eha.SensorSample.from_buffer_copy(message.data[4:])
            compare(decoded, raw, "sample")
            if topic in last and raw.seq != last[topic] + 1:
                gaps += 1
            last[topic] = raw.seq
        elif topic == "command":
            compare(decoded, resonant_eha.Command.from_buffer_copy(message.data[4:]), "command")
    summary = reader.get_summary()
    attachments = sorted(a.name for a in reader.iter_attachments())
    metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
print(json.dumps({"counts": counts, "gaps": gaps, "attachments": attachments, "kinds": sorted(kinds),
                  "lockstep": metadata["run"]["lockstep"],
                  "statistics": summary.statistics.message_count}))
"#;

#[test]
fn a_lock_step_recording_holds_every_sample_and_command_bit_exact_for_pythons_readers() {
    let _turn = one_at_a_time();
    let dir = scratch("record-lockstep");
    let mcap = dir.join("run.mcap");
    let (code, text) = hil_lockstep("1", &dir, &["--record", mcap.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let p: bridge::summary::PlantSummary = bridge_runtime::files::read_json(&dir.join("plant.json")).unwrap();
    let r = p.recording.clone().unwrap();
    assert_eq!((r.samples, r.commands, r.lost, r.error.as_deref()), (10_000, p.commands_received, 0, None), "{r:?}");
    // The writer's thread wrote the file: its CPU time is some, and less than the run's.
    assert!(r.writer_cpu_s.is_some_and(|s| s > 0.0 && s < p.duration_s.max(1.0) * 2.0), "{r:?}");
    let out = Command::new(python_with_mcap()).arg("-c").arg(READ).arg(&mcap).output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{said}{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(said.trim()).unwrap();
    assert_eq!(v["counts"]["sensor"], 10_000, "{v}");
    assert_eq!(v["counts"]["command"], p.commands_received, "{v}");
    assert_eq!(v["counts"]["events"], r.events, "{v}");
    assert_eq!((v["gaps"].as_u64(), v["lockstep"].as_str()), (Some(0), Some("true")), "{v}");
    // Tick 0 holds the safe torque (no answer is due yet): the safe state is entered and left.
    let kinds: Vec<&str> = v["kinds"].as_array().unwrap().iter().map(|k| k.as_str().unwrap()).collect();
    assert_eq!(kinds, ["run_ended", "run_started", "safe_state_entered", "safe_state_left"], "{v}");
    let attached: Vec<&str> = v["attachments"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
    assert_eq!(attached, ["params.json", "plant-run.json", "plant.json", "spec.toml"], "{v}");
    // hil inspect says the same, and exports a window for pandas.
    let (json, csv, parquet) = (dir.join("inspect.json"), dir.join("window.csv"), dir.join("window.parquet"));
    let (code, text) = hil(&[
        "inspect",
        mcap.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--parquet",
        parquet.to_str().unwrap(),
        "--from-s",
        "0.5",
        "--to-s",
        "0.6",
    ]);
    assert_eq!(code, 0, "{text}");
    let i: hil::cmd::inspect::InspectReport = bridge_runtime::files::read_json(&json).unwrap();
    let counts: Vec<(u64, u64)> = i.channels.iter().map(|c| (c.messages, c.gap_count)).collect();
    assert_eq!(counts, [(10_000, 0), (p.commands_received, 0), (r.events, 0)], "{text}");
    assert!(i.truncated.is_none() && i.foreign == 0 && i.metadata["run"]["rate_hz"] == "10000", "{text}");
    // 0.5 s to 0.6 s at 10 kHz: sample k is at (k + 1) ticks, a sum of ticks that falls a
    // rounding error short of 0.5 s at sample 4999: samples 5000 to 5999.
    let rows = std::fs::read_to_string(&csv).unwrap();
    let seqs: Vec<&str> = rows.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!((seqs.len(), seqs[0], seqs[seqs.len() - 1]), (1000, "5000", "5999"), "{text}");
    // pandas reads the Parquet as the same table, its numbers unsigned.
    let out = Command::new(python_with_pandas()).arg("-c").arg(PANDAS).arg(&parquet).arg(&csv).output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{said}{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(said.trim()).unwrap();
    assert_eq!((v["rows"].as_u64(), &v["seq"]), (Some(1000), &serde_json::json!([5000, 5999])), "{v}");
    assert_eq!((v["dtypes"]["seq"].as_str(), v["dtypes"]["sim_time_s"].as_str()), (Some("uint64"), Some("float64")));
}

#[test]
fn a_recording_cut_by_kill_9_reads_up_to_its_last_chunk() {
    let _turn = one_at_a_time();
    let dir = scratch("record-killed");
    let (ns, mcap) = (namespace("record-killed"), dir.join("cut.mcap"));
    let (plog, clog) = (dir.join("plant.log"), dir.join("controller.log"));
    let mut controller = spawn("controller", &["run", "--namespace", &ns, "--wait", "block"], &clog);
    let args = ["run", "--namespace", &ns, "--wait", "block", "--rate-hz", "1000", "--record", mcap.to_str().unwrap()];
    let mut plant = spawn("plant", &args, &plog);
    wait_for_text(&plog, ": running", 0, Duration::from_secs(30));
    std::thread::sleep(Duration::from_millis(2500));
    plant.signal(libc::SIGKILL);
    wait(&mut plant, Duration::from_secs(10), &plog);
    controller.terminate();
    wait(&mut controller, Duration::from_secs(10), &clog);
    // The stream reader reads record by record: every message of the chunks closed before the
    // kill (one each 0.5 s), then the end of the file where the next chunk was cut.
    let script = r#"
import sys
from mcap.stream_reader import StreamReader
from mcap.records import Footer, Message
n, footer, error = 0, False, ""
try:
    for record in StreamReader(open(sys.argv[1], "rb")).records:
        n += isinstance(record, Message)
        footer |= isinstance(record, Footer)
except Exception as e:
    error = type(e).__name__
print(n, "whole" if footer else f"cut {error}")
"#;
    let out = Command::new(python_with_mcap()).arg("-c").arg(script).arg(&mcap).output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{said}{}", String::from_utf8_lossy(&out.stderr));
    let (n, how) = said.trim().split_once(' ').unwrap();
    let n: u64 = n.parse().unwrap();
    // 2.5 s at 1 kHz: at least the first 1.5 s of samples and commands, and the file cut.
    assert!(n >= 3000 && how.starts_with("cut"), "{said}");
    assert!(Path::new(&mcap).metadata().unwrap().len() > 10_000);
    // hil inspect reads as much, says it is truncated, and exits 1.
    let (code, text) = hil(&["inspect", mcap.to_str().unwrap()]);
    assert!(code == 1 && text.contains("TRUNCATED") && text.contains("no gap"), "{text}");
}

#[test]
fn a_controller_killed_mid_run_is_an_event_of_the_recording_and_its_successor_takes_over() {
    let _turn = one_at_a_time();
    let dir = scratch("record-kill-event");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/controller-killed.toml");
    let (code, text) = hil(&["test", scenario.to_str().unwrap(), "--record", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let json = dir.join("inspect.json");
    let mcap = dir.join("01-controller-killed").join(hil::scenario::RECORDING);
    let (code, text) = hil(&["inspect", mcap.to_str().unwrap(), "--json", json.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let i: hil::cmd::inspect::InspectReport = bridge_runtime::files::read_json(&json).unwrap();
    assert_eq!((i.events.get("controller_gone"), i.channels[0].gap_count), (Some(&1), 0), "{text}");
    // The death is found while the plant holds the safe torque, and the new controller's first
    // answer ends it (a burst of misses in real time may add safe states of its own).
    let r = hil::recording::Recording::read(&mcap).unwrap();
    let kinds: Vec<bridge_runtime::recording::EventKind> = r.events.iter().map(|e| e.kind.clone()).collect();
    let gone = kinds.iter().position(|k| *k == bridge_runtime::recording::EventKind::ControllerGone).unwrap();
    let entered = kinds[..gone].iter().rposition(|k| *k == bridge_runtime::recording::EventKind::SafeStateEntered);
    let left = kinds[..gone].iter().rposition(|k| *k == bridge_runtime::recording::EventKind::SafeStateLeft);
    assert!(entered > left, "the death was found outside the safe state: {kinds:?}");
    assert!(kinds[gone..].contains(&bridge_runtime::recording::EventKind::SafeStateLeft), "{kinds:?}");
}
