//! `viz experiment`: the experiments' sweeps (`hil experiment ... --json`) and the linear
//! analysis' Bode data (`plant linear --json`) as a recording, on a frequency timeline; and the
//! margin curves of `hil margin --json`, on a timeline of the swept value.

use std::path::Path;

use anyhow::{Context, Result, bail};
use rerun::{RecordingStream, TimeColumn};
use serde_json::Value;

/// The frequency timeline, in mHz (a sequence: Rerun's timelines are time or sequence).
const TIMELINE: &str = "frequency_mHz";

/// The timeline of `hil margin`'s curves: the swept value in thousandths of its unit (ms: µs;
/// a probability: per mille).
const SWEEP_TIMELINE: &str = "swept_value_milli";

fn series(rec: &RecordingStream, path: &str, points: &[(f64, f64)]) -> Result<()> {
    series_on(rec, TIMELINE, path, points)
}

/// Points (x, y) on `timeline`, x in thousandths.
fn series_on(rec: &RecordingStream, timeline: &'static str, path: &str, points: &[(f64, f64)]) -> Result<()> {
    if points.is_empty() {
        return Ok(());
    }
    let xs = points.iter().map(|p| (p.0 * 1e3).round() as i64);
    rec.send_columns(
        path,
        [TimeColumn::new_sequence(timeline, xs)],
        rerun::Scalars::new(points.iter().map(|p| p.1)).columns_of_unit_batches()?,
    )?;
    Ok(())
}

/// `hil margin --json`: its curves under `margin/<dimension>/<freq>Hz/`, so that the sweeps of
/// several frequencies overlay.
fn log_margin(rec: &RecordingStream, v: &Value, points: &[Value]) -> Result<()> {
    let dimension = v.get("dimension").and_then(Value::as_str).unwrap_or("value");
    let base = format!("margin/{dimension}/{}Hz", num(v, "freq_hz").unwrap_or(0.0));
    let db = |r: &Value| Some((num(r, "value")?, 20.0 * num(r, "fundamental_reduction")?.log10()));
    series_on(
        rec,
        SWEEP_TIMELINE,
        &format!("{base}/fundamental_reduction_dB"),
        &points.iter().filter_map(db).collect::<Vec<_>>(),
    )?;
    for key in ["rms_reduction", "converge_s", "peak_torque_nm"] {
        series_on(rec, SWEEP_TIMELINE, &format!("{base}/{key}"), &column(points, "value", key))?;
    }
    let converged = |r: &Value| Some((num(r, "value")?, f64::from(u8::from(r.get("converged")?.as_bool()?))));
    series_on(
        rec,
        SWEEP_TIMELINE,
        &format!("{base}/converged"),
        &points.iter().filter_map(converged).collect::<Vec<_>>(),
    )?;
    Ok(())
}

fn num(v: &Value, key: &str) -> Option<f64> {
    v.get(key).and_then(Value::as_f64)
}

fn column(records: &[Value], x: &str, y: &str) -> Vec<(f64, f64)> {
    records.iter().filter_map(|r| Some((num(r, x)?, num(r, y)?))).collect()
}

/// The largest results file read, bytes (a sweep of a thousand points is well under 1 MiB).
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// Reads one results file as JSON (at most [`MAX_FILE_BYTES`]).
pub fn read(path: &Path) -> Result<Value> {
    let text = bridge::files::read_capped(path, MAX_FILE_BYTES)?;
    serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))
}

/// Logs one results file read by [`read`]; returns what it was.
pub fn log_file(rec: &RecordingStream, path: &Path, v: &Value) -> Result<&'static str> {
    if let Some(records) = v.as_array() {
        // `hil experiment passive`
        series(rec, "passive/rms_kN_per_mm", &column(records, "freq_hz", "apparent_stiffness_rms_kn_per_mm"))?;
        series(
            rec,
            "passive/fundamental_kN_per_mm",
            &column(records, "freq_hz", "apparent_stiffness_fundamental_kn_per_mm"),
        )?;
        return Ok("passive sweep");
    }
    if let Some(records) = v.get("records").and_then(Value::as_array) {
        // `hil experiment active`: every method it has (search, adaptive, controller-cmd)
        let mut methods: Vec<&str> = Vec::new();
        for m in records.iter().filter_map(|r| r.get("method").and_then(Value::as_str)) {
            if !methods.contains(&m) {
                methods.push(m);
            }
        }
        for method in methods {
            let r: Vec<Value> =
                records.iter().filter(|r| r.get("method").and_then(Value::as_str) == Some(method)).cloned().collect();
            series(
                rec,
                &format!("active/stiffness/{method}/rms_kN_per_mm"),
                &column(&r, "freq_hz", "apparent_stiffness_rms_kn_per_mm"),
            )?;
            series(
                rec,
                &format!("active/stiffness/{method}/fundamental_kN_per_mm"),
                &column(&r, "freq_hz", "apparent_stiffness_fundamental_kn_per_mm"),
            )?;
            series(rec, &format!("active/torque/{method}_Nm"), &column(&r, "freq_hz", "torque_amplitude_nm"))?;
        }
        series(rec, "active/torque/loss_free_Nm", &column(records, "freq_hz", "loss_free_torque_nm"))?;
        series(
            rec,
            "active/stiffness/spring_alone_kN_per_mm",
            &records
                .iter()
                .filter_map(|r| {
                    Some((num(r, "freq_hz")?, num(r, "apparent_stiffness_rms_kn_per_mm")? * num(r, "rms_reduction")?))
                })
                .collect::<Vec<_>>(),
        )?;
        return Ok("active sweep");
    }
    if let (Some(points), Some(_)) = (v.get("points").and_then(Value::as_array), v.get("dimension")) {
        log_margin(rec, v, points)?;
        return Ok("margin sweep");
    }
    if let Some(bode) = v.get("bode").and_then(Value::as_array) {
        // `plant linear --json`
        series(
            rec,
            "bode/torque/eq6_compliant_Nm_per_m",
            &column(bode, "freq_hz", "torque_per_displacement_nm_per_m"),
        )?;
        series(
            rec,
            "bode/torque/eq10_rigid_Nm_per_m",
            &column(bode, "freq_hz", "torque_per_displacement_rigid_nm_per_m"),
        )?;
        series(
            rec,
            "bode/force/eq7_compliant_N_per_m",
            &column(bode, "freq_hz", "passive_force_per_displacement_n_per_m"),
        )?;
        series(
            rec,
            "bode/force/eq11_rigid_N_per_m",
            &column(bode, "freq_hz", "passive_force_per_displacement_rigid_n_per_m"),
        )?;
        series(rec, "bode/phase/eq6_deg", &column(bode, "freq_hz", "torque_phase_deg"))?;
        series(rec, "bode/phase/eq7_deg", &column(bode, "freq_hz", "passive_force_phase_deg"))?;
        return Ok("linear analysis (Bode data of eqs 6, 7, 10, 11)");
    }
    bail!("{}: neither `hil experiment`, `hil margin` nor `plant linear` results", path.display())
}
