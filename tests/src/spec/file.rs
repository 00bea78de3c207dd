//! A spec from a file: its keys laid over the flags' values (`hil run --spec F.toml`), or over
//! any spec (a scenario's `[run]`), and checked as the flags are.

use std::path::Path;

use anyhow::Result;
use bridge_runtime::cli::bad_input;

use super::{CheckedSpec, RunSpec};

/// The largest spec file read, bytes.
pub const MAX_SPEC_BYTES: u64 = 1 << 20;

/// The spec `hil run` runs: the flags' spec, or with `--spec F` the file's keys over the
/// flags' defaults and the flags given (`explicit`: their clap ids) over both. The flags' spec
/// is checked as clap parsed it; a file's goes through the same parser once, so a file's value
/// out of its range is refused as a flag's would be, and a key the spec does not have is named.
pub fn resolve(flags: &RunSpec, file: Option<&Path>, explicit: &[String]) -> Result<CheckedSpec> {
    let Some(path) = file else { return Ok(CheckedSpec::parsed(flags.clone())) };
    let text = bridge_runtime::files::read_capped(path, MAX_SPEC_BYTES).map_err(bad_input)?;
    let origin = path.display().to_string();
    let table: toml::Table = plant::config_file::parse(&text, &origin).map_err(bad_input)?;
    over(flags, table, explicit, &origin)
}

/// `table`'s keys over `base` (as [`resolve`] lays a file over the flags), checked as the flags
/// are; a bad key or value is bad input naming `origin` and the key.
pub fn over(base: &RunSpec, table: toml::Table, explicit: &[String], origin: &str) -> Result<CheckedSpec> {
    let given = serde_json::to_value(base)?;
    let mut merged = given.clone();
    overlay(&mut merged, serde_json::to_value(&table)?);
    for id in explicit {
        take_key(&mut merged, &given, id);
    }
    unknown_key(&merged, &given, origin)?;
    let spec: RunSpec = serde_path_to_error::deserialize(merged.clone()).map_err(|e| {
        let at = flattened_key(&merged).unwrap_or_else(|| e.path().to_string());
        bad_input(anyhow::anyhow!("{origin}: `{at}`: {}", e.inner()))
    })?;
    spec.checked().map_err(|e| bad_input(anyhow::anyhow!("{origin}: {e:#}")))
}

/// A top-level key the spec does not have, named (serde, which has the flattened excitation's
/// keys to collect, cannot say which).
fn unknown_key(merged: &serde_json::Value, known: &serde_json::Value, origin: &str) -> Result<()> {
    let (Some(merged), Some(known)) = (merged.as_object(), known.as_object()) else { return Ok(()) };
    match merged.keys().find(|k| !known.contains_key(*k)) {
        Some(k) => {
            let keys: Vec<String> = known.keys().map(|k| format!("`{k}`")).collect();
            let m = format!("{origin}: `{k}`: unknown field `{k}`, expected one of {}", keys.join(", "));
            Err(bad_input(anyhow::anyhow!(m)))
        }
        None => Ok(()),
    }
}

/// The key of a flattened part's value that does not parse (serde's path stops at the part):
/// the part read alone names it.
fn flattened_key(merged: &serde_json::Value) -> Option<String> {
    let path = |e: serde_path_to_error::Error<serde_json::Error>| Some(e.path().to_string()).filter(|p| p != ".");
    let excitation = serde_path_to_error::deserialize::<_, plant::cli::ExcitationArgs>(merged.clone()).err();
    let under_test = serde_path_to_error::deserialize::<_, super::UnderTest>(merged.clone()).err();
    excitation.and_then(path).or_else(|| under_test.and_then(path))
}

/// `top`'s keys set to `over`'s, table by table.
fn overlay(top: &mut serde_json::Value, over: serde_json::Value) {
    match (top, over) {
        (serde_json::Value::Object(t), serde_json::Value::Object(o)) => {
            for (k, v) in o {
                match t.get_mut(&k) {
                    Some(slot) if slot.is_object() && v.is_object() => overlay(slot, v),
                    _ => {
                        t.insert(k, v);
                    }
                }
            }
        }
        (t, o) => *t = o,
    }
}

/// Sets key `id` wherever `from` has it (in a section or at the top) to `from`'s value.
fn take_key(to: &mut serde_json::Value, from: &serde_json::Value, id: &str) {
    let (Some(to), Some(from)) = (to.as_object_mut(), from.as_object()) else { return };
    if let Some(v) = from.get(id).filter(|v| !v.is_object()) {
        to.insert(id.to_string(), v.clone());
        return;
    }
    for (k, section) in from.iter().filter(|(_, v)| v.is_object()) {
        if let Some(slot) = to.get_mut(k) {
            take_key(slot, section, id);
        }
    }
}
