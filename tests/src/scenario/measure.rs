//! What a check measures: over a window, from the whole excitation periods inside it
//! (`periods.csv`); without a window, a count or a peak is the plant's own total of the whole
//! run (tick for tick), and a force or torque figure the periods after settling.

use bridge_runtime::periods::PeriodRecord;

use super::expect::{Check, Percentile};
use crate::session::RunSummary;

/// What a run gives a check.
pub struct Evidence<'a> {
    /// The run's summary.
    pub summary: &'a RunSummary,
    /// Its period log.
    pub periods: &'a [PeriodRecord],
    /// The flex plate's stiffness k, N/m: k·X is the force of the plate alone.
    pub spring_n_per_m: f64,
    /// Tick rate, Hz.
    pub rate_hz: f64,
}

/// A check's measured value, or why there is none (a failed check).
pub type Measured = Result<f64, String>;

impl Evidence<'_> {
    /// The periods wholly inside `from_s..to_s` (within half a tick).
    pub fn within(&self, (from_s, to_s): (f64, f64)) -> Vec<&PeriodRecord> {
        let tol = 0.5 / self.rate_hz;
        self.periods.iter().filter(|p| p.end_s - 1.0 / p.freq_hz >= from_s - tol && p.end_s <= to_s + tol).collect()
    }

    /// Measures `check` over `window` (`windowed`: the expectation gave one).
    pub fn measure(&self, check: &Check, window: (f64, f64), windowed: bool) -> Measured {
        let plant = &self.summary.plant;
        let whole = |count: u64| (!windowed).then_some(count as f64);
        // Tick 0 holds the safe torque by design (no answer is due yet): not an outage's.
        let safe_ticks = plant.safe_state_ticks.saturating_sub(u64::from(plant.cycles > 0));
        let total = match check {
            Check::RoundTripUs { percentile, .. } => Some(round_trip_us(&plant.latency_ns.round_trip, *percentile)),
            Check::Accounted {} => Some(f64::from(u8::from(self.summary.accounting.accounted))),
            Check::TorquePeakNm { .. } if !windowed => Some(plant.peak_torque_nm),
            Check::SafeStateTicks { .. } => whole(safe_ticks),
            Check::EnvelopeTicks { .. } => whole(plant.envelope_ticks),
            Check::RejectedCommands { .. } => whole(plant.rejected_commands),
            Check::SafeStateFraction { .. } if !windowed => Some(ratio(safe_ticks, plant.cycles)),
            Check::DeadlineMissRate { .. } if !windowed => Some(ratio(plant.deadline_misses, plant.cycles)),
            _ => None,
        };
        if let Some(v) = total {
            return Ok(v);
        }
        let periods = self.within(window);
        if periods.is_empty() {
            return Err(format!("no whole excitation period between {} s and {} s", window.0, window.1));
        }
        Ok(match check {
            Check::ForceRmsReduction { .. } => {
                let spring: f64 = periods.iter().map(|p| self.spring_n(p).powi(2) / 2.0).sum();
                (spring / periods.iter().map(|p| p.force_rms_n.powi(2)).sum::<f64>()).sqrt()
            }
            Check::FundamentalReductionDb { .. } => self.reduction_db(&periods),
            Check::ConvergeS { threshold_db, periods: n, .. } => {
                return self.converge_s(&periods, window.0, *threshold_db, *n);
            }
            Check::TorquePeakNm { .. } => periods.iter().map(|p| p.torque_peak_nm).fold(0.0, f64::max),
            Check::TorqueRmsNm { .. } => {
                let ticks: f64 = periods.iter().map(|p| self.ticks(p)).sum();
                (periods.iter().map(|p| p.torque_rms_nm.powi(2) * self.ticks(p)).sum::<f64>() / ticks).sqrt()
            }
            Check::SafeStateTicks { .. } => periods.iter().map(|p| p.safe_ticks as f64).sum(),
            Check::EnvelopeTicks { .. } => periods.iter().map(|p| p.envelope_ticks as f64).sum(),
            Check::RejectedCommands { .. } => periods.iter().map(|p| p.rejected_commands as f64).sum(),
            Check::SafeStateFraction { .. } => self.fraction(&periods, |p| p.safe_ticks),
            Check::DeadlineMissRate { .. } => self.fraction(&periods, |p| p.missed_ticks),
            // Measured above, over the whole run.
            Check::RoundTripUs { .. } | Check::Accounted {} => return Err("a whole-run check".into()),
        })
    }

    /// The flex plate's force alone over a period: k·X, N.
    fn spring_n(&self, p: &PeriodRecord) -> f64 {
        self.spring_n_per_m * p.amplitude_mm * 1e-3
    }

    /// A period's ticks, as the plant ran them (a stall of its process skips some).
    fn ticks(&self, p: &PeriodRecord) -> f64 {
        p.ticks as f64
    }

    /// 20·log10(k·X / |F₁|) over periods, their squares summed.
    fn reduction_db(&self, periods: &[&PeriodRecord]) -> f64 {
        let spring: f64 = periods.iter().map(|p| self.spring_n(p).powi(2)).sum();
        let force: f64 = periods.iter().map(|p| p.force_fundamental_n.powi(2)).sum();
        10.0 * (spring / force).log10()
    }

    fn fraction(&self, periods: &[&PeriodRecord], count: impl Fn(&PeriodRecord) -> u64) -> f64 {
        let ticks: f64 = periods.iter().map(|p| self.ticks(p)).sum();
        periods.iter().map(|p| count(p) as f64).sum::<f64>() / ticks.max(1.0)
    }

    /// From `from_s`, the end of the first period of the last run of `n` periods whose reduction
    /// is below `threshold_db` (0 when none is): from there to the window's end every run of `n`
    /// is at or above it. None converged when the last run is below.
    fn converge_s(&self, periods: &[&PeriodRecord], from_s: f64, threshold_db: f64, n: usize) -> Measured {
        let n = n.clamp(1, periods.len());
        let below: Vec<bool> = periods.windows(n).map(|w| self.reduction_db(w) < threshold_db).collect();
        match below.iter().rposition(|&b| b) {
            None => Ok(0.0),
            Some(j) if j + 1 == below.len() => Err(format!(
                "not converged: the last {n} periods reduce the fundamental by less than {threshold_db} dB"
            )),
            Some(j) => Ok(periods[j].end_s - from_s),
        }
    }
}

fn ratio(n: u64, d: u64) -> f64 {
    n as f64 / d.max(1) as f64
}

fn round_trip_us(p: &bridge::summary::Percentiles, which: Percentile) -> f64 {
    let ns = match which {
        Percentile::P50 => p.p50,
        Percentile::P90 => p.p90,
        Percentile::P99 => p.p99,
        Percentile::P999 => p.p999,
        Percentile::P9999 => p.p9999,
        Percentile::Max => p.max,
    };
    ns as f64 * 1e-3
}
