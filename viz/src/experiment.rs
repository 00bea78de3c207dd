//! `viz experiment`: the experiments' sweeps (`hil experiment ... --json`) and the linear
//! analysis' Bode data (`plant linear --json`) as a recording, on a frequency timeline; and the
//! margin curves of `hil margin --json`, on a timeline of the swept value. Each file is read as
//! the type that wrote it (`bridge_runtime::results`, `plant::linear`): a renamed or missing field is an
//! error naming it.

use std::path::Path;

use anyhow::{Context, Result, bail};
use bridge_runtime::results::{ActiveRecord, ActiveReport, MarginReport, PassiveRecord};
use plant::linear::{BodePoint, LinearReport};
use rerun::{RecordingStream, TimeColumn};
use serde_json::Value;

/// The frequency timeline, in mHz (a sequence: Rerun's timelines are time or sequence).
const TIMELINE: &str = "frequency_mHz";

/// The timeline of `hil margin`'s curves: the swept value in thousandths of its unit (ms: µs;
/// a probability: per mille).
const SWEEP_TIMELINE: &str = "swept_value_milli";

/// The largest results file read, bytes (a sweep of a thousand points is well under 1 MiB).
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// A results file, as its type.
#[derive(Debug, Clone)]
pub enum Results {
    /// `hil experiment passive`.
    Passive(Vec<PassiveRecord>),
    /// `hil experiment active`.
    Active(ActiveReport),
    /// `hil margin`.
    Margin(MarginReport),
    /// `plant linear`.
    Linear(Box<LinearReport>),
}

/// Reads one results file (at most [`MAX_FILE_BYTES`]) as the type its shape says it is.
pub fn read(path: &Path) -> Result<Results> {
    let text = bridge_runtime::files::read_capped(path, MAX_FILE_BYTES)?;
    let v: Value = serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let has = |key: &str| v.get(key).is_some();
    Ok(if v.is_array() {
        Results::Passive(typed(v, path)?)
    } else if has("records") {
        Results::Active(typed(v, path)?)
    } else if has("points") && has("dimension") {
        Results::Margin(typed(v, path)?)
    } else if has("bode") {
        Results::Linear(Box::new(typed(v, path)?))
    } else {
        bail!("{}: neither `hil experiment`, `hil margin` nor `plant linear` results", path.display())
    })
}

/// `v` as a `T`, an error naming the field that is not `T`'s.
fn typed<T: serde::de::DeserializeOwned>(v: Value, path: &Path) -> Result<T> {
    serde_path_to_error::deserialize(v).map_err(|e| {
        let what = std::any::type_name::<T>().rsplit("::").next().unwrap_or("results").trim_end_matches('>');
        anyhow::anyhow!("{}: not a {what}: `{}`: {}", path.display(), e.path(), e.inner())
    })
}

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
fn log_margin(rec: &RecordingStream, r: &MarginReport) -> Result<()> {
    let base = format!("margin/{}/{}Hz", r.dimension, r.freq_hz);
    let curve = |y: &dyn Fn(&bridge_runtime::results::MarginPoint) -> Option<f64>| -> Vec<(f64, f64)> {
        r.points.iter().filter_map(|p| Some((p.value, y(p)?))).collect()
    };
    series_on(
        rec,
        SWEEP_TIMELINE,
        &format!("{base}/fundamental_reduction_dB"),
        &curve(&|p| Some(20.0 * p.fundamental_reduction.log10())),
    )?;
    series_on(rec, SWEEP_TIMELINE, &format!("{base}/rms_reduction"), &curve(&|p| Some(p.rms_reduction)))?;
    series_on(rec, SWEEP_TIMELINE, &format!("{base}/converge_s"), &curve(&|p| p.converge_s))?;
    series_on(rec, SWEEP_TIMELINE, &format!("{base}/peak_torque_nm"), &curve(&|p| Some(p.peak_torque_nm)))?;
    series_on(rec, SWEEP_TIMELINE, &format!("{base}/converged"), &curve(&|p| Some(f64::from(u8::from(p.converged)))))?;
    Ok(())
}

/// `hil experiment active`: every method it has (search, adaptive, controller-cmd).
fn log_active(rec: &RecordingStream, report: &ActiveReport) -> Result<()> {
    let records = &report.records;
    let mut methods: Vec<&str> = Vec::new();
    for r in records {
        if !methods.contains(&r.method.as_str()) {
            methods.push(&r.method);
        }
    }
    let of = |m: &str, y: fn(&ActiveRecord) -> f64| -> Vec<(f64, f64)> {
        records.iter().filter(|r| r.method == m).map(|r| (r.freq_hz, y(r))).collect()
    };
    for m in methods {
        series(rec, &format!("active/stiffness/{m}/rms_kN_per_mm"), &of(m, |r| r.apparent_stiffness_rms_kn_per_mm))?;
        let fundamental = of(m, |r| r.apparent_stiffness_fundamental_kn_per_mm);
        series(rec, &format!("active/stiffness/{m}/fundamental_kN_per_mm"), &fundamental)?;
        series(rec, &format!("active/torque/{m}_Nm"), &of(m, |r| r.torque_amplitude_nm))?;
    }
    let all = |y: fn(&ActiveRecord) -> f64| -> Vec<(f64, f64)> { records.iter().map(|r| (r.freq_hz, y(r))).collect() };
    series(rec, "active/torque/loss_free_Nm", &all(|r| r.loss_free_torque_nm))?;
    let spring = all(|r| r.apparent_stiffness_rms_kn_per_mm * r.rms_reduction);
    series(rec, "active/stiffness/spring_alone_kN_per_mm", &spring)
}

/// `plant linear --json`: the Bode data of eqs 6, 7, 10 and 11.
fn log_bode(rec: &RecordingStream, bode: &[BodePoint]) -> Result<()> {
    let of = |y: fn(&BodePoint) -> f64| -> Vec<(f64, f64)> { bode.iter().map(|b| (b.freq_hz, y(b))).collect() };
    series(rec, "bode/torque/eq6_compliant_Nm_per_m", &of(|b| b.torque_per_displacement_nm_per_m))?;
    series(rec, "bode/torque/eq10_rigid_Nm_per_m", &of(|b| b.torque_per_displacement_rigid_nm_per_m))?;
    series(rec, "bode/force/eq7_compliant_N_per_m", &of(|b| b.passive_force_per_displacement_n_per_m))?;
    series(rec, "bode/force/eq11_rigid_N_per_m", &of(|b| b.passive_force_per_displacement_rigid_n_per_m))?;
    series(rec, "bode/phase/eq6_deg", &of(|b| b.torque_phase_deg))?;
    series(rec, "bode/phase/eq7_deg", &of(|b| b.passive_force_phase_deg))
}

/// Logs one results file read by [`read`]; returns what it was.
pub fn log_file(rec: &RecordingStream, results: &Results) -> Result<&'static str> {
    match results {
        Results::Passive(records) => {
            let of = |y: fn(&PassiveRecord) -> f64| -> Vec<(f64, f64)> {
                records.iter().map(|r| (r.freq_hz, y(r))).collect()
            };
            series(rec, "passive/rms_kN_per_mm", &of(|r| r.apparent_stiffness_rms_kn_per_mm))?;
            series(rec, "passive/fundamental_kN_per_mm", &of(|r| r.apparent_stiffness_fundamental_kn_per_mm))?;
            Ok("passive sweep")
        }
        Results::Active(report) => log_active(rec, report).map(|()| "active sweep"),
        Results::Margin(report) => log_margin(rec, report).map(|()| "margin sweep"),
        Results::Linear(report) => {
            log_bode(rec, &report.bode).map(|()| "linear analysis (Bode data of eqs 6, 7, 10, 11)")
        }
    }
}
