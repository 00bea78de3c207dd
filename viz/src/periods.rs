//! `viz periods`: a run's period log (`periods.csv`) as a recording on simulated time (the
//! `sim_time` timeline of the live view): the net force's fundamental and RMS beside the flex
//! plate's k·X, the applied torque's peak, RMS and mean, and each period's safe-state, missed
//! and refused ticks. A window of it is a failing `hil test` check's evidence.

use anyhow::Result;
use bridge_runtime::cli::viz::PeriodsArgs;
use bridge_runtime::periods::PeriodRecord;
use rerun::{RecordingStream, TimeColumn};

/// The periods of `a`'s window, read as the plant wrote them (a bad file: an error naming its
/// line).
pub fn read(a: &PeriodsArgs) -> Result<Vec<PeriodRecord>> {
    let all = PeriodRecord::read_csv(&a.periods)?;
    let inside = |p: &PeriodRecord| a.from_s.is_none_or(|f| p.end_s >= f) && a.to_s.is_none_or(|t| p.end_s <= t);
    Ok(all.into_iter().filter(inside).collect())
}

/// An entity path and its value in a period.
type Series<'a> = (&'static str, &'a dyn Fn(&PeriodRecord) -> f64);

/// Logs the periods, each at its end on `sim_time`, for a flex plate of `spring_n_per_m`.
pub fn log(rec: &RecordingStream, periods: &[PeriodRecord], spring_n_per_m: f64) -> Result<()> {
    let series: [Series; 9] = [
        ("periods/force/plate_kX_N", &|p| spring_n_per_m * p.amplitude_mm * 1e-3),
        ("periods/force/net_fundamental_N", &|p| p.force_fundamental_n),
        ("periods/force/net_rms_N", &|p| p.force_rms_n),
        ("periods/torque/peak_Nm", &|p| p.torque_peak_nm),
        ("periods/torque/rms_Nm", &|p| p.torque_rms_nm),
        ("periods/torque/mean_Nm", &|p| p.torque_mean_nm),
        ("periods/ticks/safe_state", &|p| p.safe_ticks as f64),
        ("periods/ticks/missed", &|p| p.missed_ticks as f64),
        ("periods/ticks/rejected_commands", &|p| p.rejected_commands as f64),
    ];
    if periods.is_empty() {
        return Ok(());
    }
    for (path, value) in series {
        rec.send_columns(
            path,
            [TimeColumn::new_duration_secs("sim_time", periods.iter().map(|p| p.end_s))],
            rerun::Scalars::new(periods.iter().map(value)).columns_of_unit_batches()?,
        )?;
    }
    Ok(())
}
