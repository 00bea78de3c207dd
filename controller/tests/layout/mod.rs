//! The contract's layout as Rust has it, as `key value` pairs: what the C header and the Python
//! mirror must reproduce exactly.

use std::collections::BTreeMap;
use std::mem::{align_of, offset_of, size_of};

use bridge::params::{ParamReply, ParamRequest};
use bridge::{Channels, Command, SensorSample, command_flags, sensor_flags};

/// Every size, alignment, offset, flag bit and type name of the contract.
pub fn rust_layout() -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        m.insert(k.to_string(), v);
    };
    put("SensorSample.size", size_of::<SensorSample>().to_string());
    put("SensorSample.align", align_of::<SensorSample>().to_string());
    put("SensorSample.type_name", SensorSample::TYPE_NAME.to_string());
    for (field, offset) in [
        ("seq", offset_of!(SensorSample, seq)),
        ("tick_time_ns", offset_of!(SensorSample, tick_time_ns)),
        ("send_time_ns", offset_of!(SensorSample, send_time_ns)),
        ("sim_time_s", offset_of!(SensorSample, sim_time_s)),
        ("channels", offset_of!(SensorSample, channels)),
        ("applied_torque_nm", offset_of!(SensorSample, applied_torque_nm)),
        ("flags", offset_of!(SensorSample, flags)),
        ("round_trip_ns", offset_of!(SensorSample, round_trip_ns)),
    ] {
        put(&format!("SensorSample.{field}"), offset.to_string());
    }
    put("Channels.size", size_of::<Channels>().to_string());
    // Read from the type (`offset_of!`), not assumed as 8·i.
    for (name, offset) in Channels::NAMES.iter().zip(Channels::OFFSETS) {
        put(&format!("Channels.{name}"), offset.to_string());
    }
    put("Command.size", size_of::<Command>().to_string());
    put("Command.align", align_of::<Command>().to_string());
    put("Command.type_name", Command::TYPE_NAME.to_string());
    for (field, offset) in [
        ("answers_seq", offset_of!(Command, answers_seq)),
        ("seq", offset_of!(Command, seq)),
        ("torque_demand_nm", offset_of!(Command, torque_demand_nm)),
        ("receive_time_ns", offset_of!(Command, receive_time_ns)),
        ("send_time_ns", offset_of!(Command, send_time_ns)),
        ("flags", offset_of!(Command, flags)),
        ("reserved", offset_of!(Command, reserved)),
    ] {
        put(&format!("Command.{field}"), offset.to_string());
    }
    params_layout(&mut put);
    for (name, bit) in [
        ("COMMAND_MISSING", sensor_flags::COMMAND_MISSING),
        ("COMMAND_LATE", sensor_flags::COMMAND_LATE),
        ("SAFE_STATE", sensor_flags::SAFE_STATE),
        ("PEAK_LIMIT", sensor_flags::PEAK_LIMIT),
        ("CONTINUOUS_LIMIT", sensor_flags::CONTINUOUS_LIMIT),
        ("RELIEF_OPEN", sensor_flags::RELIEF_OPEN),
        ("PRESSURE_FLOOR", sensor_flags::PRESSURE_FLOOR),
        ("COMMAND_REJECTED", sensor_flags::COMMAND_REJECTED),
        ("END_OF_RUN", sensor_flags::END_OF_RUN),
        ("HANDSHAKE", sensor_flags::HANDSHAKE),
        ("OUT_OF_ENVELOPE", sensor_flags::OUT_OF_ENVELOPE),
        ("STALLED", sensor_flags::STALLED),
        ("BACKLOG", sensor_flags::BACKLOG),
        ("KNOWN", sensor_flags::KNOWN),
    ] {
        put(&format!("SensorFlags.{name}"), bit.to_string());
    }
    for (name, bit) in [
        ("INPUT_REJECTED", command_flags::INPUT_REJECTED),
        ("OUTPUT_LIMITED", command_flags::OUTPUT_LIMITED),
        ("HANDSHAKE", command_flags::HANDSHAKE),
    ] {
        put(&format!("CommandFlags.{name}"), bit.to_string());
    }
    m
}

/// Live tuning's two payloads.
fn params_layout(put: &mut impl FnMut(&str, String)) {
    put("ParamRequest.size", size_of::<ParamRequest>().to_string());
    put("ParamRequest.align", align_of::<ParamRequest>().to_string());
    put("ParamRequest.type_name", ParamRequest::TYPE_NAME.to_string());
    for (field, offset) in [
        ("op", offset_of!(ParamRequest, op)),
        ("reserved", offset_of!(ParamRequest, reserved)),
        ("name", offset_of!(ParamRequest, name)),
        ("value", offset_of!(ParamRequest, value)),
        ("at_tick", offset_of!(ParamRequest, at_tick)),
    ] {
        put(&format!("ParamRequest.{field}"), offset.to_string());
    }
    put("ParamReply.size", size_of::<ParamReply>().to_string());
    put("ParamReply.align", align_of::<ParamReply>().to_string());
    put("ParamReply.type_name", ParamReply::TYPE_NAME.to_string());
    for (field, offset) in [
        ("status", offset_of!(ParamReply, status)),
        ("index", offset_of!(ParamReply, index)),
        ("count", offset_of!(ParamReply, count)),
        ("reserved", offset_of!(ParamReply, reserved)),
        ("name", offset_of!(ParamReply, name)),
        ("unit", offset_of!(ParamReply, unit)),
        ("range", offset_of!(ParamReply, range)),
        ("value", offset_of!(ParamReply, value)),
        ("previous", offset_of!(ParamReply, previous)),
        ("min", offset_of!(ParamReply, min)),
        ("max", offset_of!(ParamReply, max)),
        ("tick", offset_of!(ParamReply, tick)),
    ] {
        put(&format!("ParamReply.{field}"), offset.to_string());
    }
}

/// `key value` lines (the value is the rest of the line) as a map.
pub fn parse(text: &str) -> BTreeMap<String, String> {
    text.lines().filter_map(|l| l.split_once(' ')).map(|(k, v)| (k.to_string(), v.trim().to_string())).collect()
}

/// Panics with every key that differs.
pub fn assert_same(what: &str, theirs: &BTreeMap<String, String>) {
    let ours = rust_layout();
    let mut diff = Vec::new();
    for (k, v) in &ours {
        match theirs.get(k) {
            Some(t) if t == v => {}
            Some(t) => diff.push(format!("{k}: Rust {v}, {what} {t}")),
            None => diff.push(format!("{k}: Rust {v}, missing in {what}")),
        }
    }
    for k in theirs.keys().filter(|k| !ours.contains_key(*k)) {
        diff.push(format!("{k}: in {what} only"));
    }
    assert!(diff.is_empty(), "{what} differs from the Rust layout:\n{}", diff.join("\n"));
}
