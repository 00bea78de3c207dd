//! What the plant measures while it runs: the transmitted force and the applied torque over
//! whole periods after settling (the run's [`ForceSummary`]) and period by period
//! (`periods.csv`). Preallocated: pushing a tick allocates nothing.

use bridge::summary::ForceSummary;
use bridge_runtime::periods::PeriodRecord;

use crate::measure::{self, Harmonic};

/// How close to zero a displacement sample counts as on the zero crossing, m (far above the
/// rounding of x = X·sin(2πft), far below one tick's travel).
const CROSSING_M: f64 = 1e-12;

/// The loop's running totals a period's counts are taken from.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Tally {
    pub safe: u64,
    pub missed: u64,
    pub rejected: u64,
    pub envelope: u64,
}

/// One tick as the meter reads it: `torque` was held over the tick ending at `t`, of length
/// `dt`; the excitation was at `freq_hz` and `amplitude_m` at `t`; `tally` is the totals with
/// this tick counted.
#[derive(Debug, Clone, Copy)]
pub(super) struct TickReading {
    pub t: f64,
    pub dt: f64,
    pub x: f64,
    pub freq_hz: f64,
    pub amplitude_m: f64,
    pub force: f64,
    pub torque: f64,
    pub tally: Tally,
}

/// Measures the transmitted force and the applied torque: over whole periods after settling
/// (restarted when the excitation's frequency or amplitude changes), and period by period.
/// Preallocated.
pub(super) struct ForceMeter {
    settle_s: f64,
    /// The frequency and the amplitude the whole-period measure is at.
    pub freq: f64,
    amplitude_m: f64,
    force: Harmonic,
    torque: Harmonic,
    start_s: Option<f64>,
    pub whole: Option<(Harmonic, Harmonic, f64)>,
    periods_done: u64,
    period: PeriodAccumulator,
    last_x: f64,
    last_crossing_s: Option<f64>,
    /// The totals through the last tick pushed.
    last_tally: Tally,
    pub log: Vec<PeriodRecord>,
    pub dropped: u64,
}

/// One period's sums, between upward zero crossings.
struct PeriodAccumulator {
    force: Harmonic,
    torque: Harmonic,
    torque_sum_sq: f64,
    torque_peak: f64,
    ticks: u64,
    /// The totals at its start.
    tally: Tally,
}

impl PeriodAccumulator {
    fn new(freq_hz: f64, tally: Tally) -> Self {
        let f = freq_hz.max(1e-9);
        Self {
            force: Harmonic::new(f),
            torque: Harmonic::new(f),
            torque_sum_sq: 0.0,
            torque_peak: 0.0,
            ticks: 0,
            tally,
        }
    }

    /// The period's row, ending at `end` with `amplitude_m`, its counts up to `tally`.
    fn record(&self, end_s: f64, start_s: f64, amplitude_m: f64, tally: Tally) -> PeriodRecord {
        let (f, q) = (self.force.summary(), self.torque.summary());
        PeriodRecord {
            end_s,
            freq_hz: 1.0 / (end_s - start_s),
            force_fundamental_n: f.fundamental_amplitude,
            force_rms_n: f.rms,
            torque_mean_nm: q.mean,
            torque_amplitude_nm: q.fundamental_amplitude,
            amplitude_mm: amplitude_m * 1e3,
            torque_rms_nm: (self.torque_sum_sq / self.ticks.max(1) as f64).sqrt(),
            torque_peak_nm: self.torque_peak,
            safe_ticks: tally.safe - self.tally.safe,
            missed_ticks: tally.missed - self.tally.missed,
            rejected_commands: tally.rejected - self.tally.rejected,
            envelope_ticks: tally.envelope - self.tally.envelope,
            ticks: self.ticks,
        }
    }
}

impl ForceMeter {
    pub fn new(settle_s: f64, freq: f64, capacity: usize) -> Self {
        let f = freq.max(1e-9);
        Self {
            settle_s,
            freq: f,
            amplitude_m: 0.0,
            force: Harmonic::new(f),
            torque: Harmonic::new(f),
            start_s: None,
            whole: None,
            periods_done: 0,
            period: PeriodAccumulator::new(f, Tally::default()),
            last_x: 0.0,
            last_crossing_s: None,
            last_tally: Tally::default(),
            log: resident(capacity),
            dropped: 0,
        }
    }

    /// Adds a tick. Its torque is placed at the tick's start, where the controller's demand for
    /// it was evaluated, so its phase is the demand's.
    #[inline]
    pub fn push(&mut self, r: &TickReading) {
        let TickReading { t, dt, x, freq_hz, amplitude_m, force, torque, tally } = *r;
        // Period by period, between upward zero crossings of x. A sample that falls on the
        // crossing reads ±1e-20 m or so: within CROSSING_M it is the crossing (else rounding
        // would make one period a tick long and the next a tick short, and their fundamentals
        // leak the force's harmonics).
        if self.last_x < -CROSSING_M && x >= -CROSSING_M {
            if let Some(last) = self.last_crossing_s {
                let record = self.period.record(t, last, amplitude_m, self.last_tally);
                if self.log.len() < self.log.capacity() {
                    self.log.push(record);
                } else {
                    self.dropped += 1;
                }
            }
            self.last_crossing_s = Some(t);
            self.period = PeriodAccumulator::new(freq_hz, self.last_tally);
        }
        self.last_x = x;
        self.last_tally = tally;
        let p = &mut self.period;
        p.force.push(t, force);
        p.torque.push(t - dt, torque);
        (p.torque_sum_sq, p.torque_peak, p.ticks) =
            (p.torque_sum_sq + torque * torque, p.torque_peak.max(torque.abs()), p.ticks + 1);
        // Whole periods after settling, at one frequency and amplitude.
        if t <= self.settle_s {
            return;
        }
        if freq_hz != self.freq || amplitude_m != self.amplitude_m || self.start_s.is_none() {
            (self.freq, self.amplitude_m) = (freq_hz.max(1e-9), amplitude_m);
            self.force = Harmonic::new(self.freq);
            self.torque = Harmonic::new(self.freq);
            self.start_s = Some(t);
            self.periods_done = 0;
            self.whole = None;
        }
        self.force.push(t, force);
        self.torque.push(t - dt, torque);
        let periods = ((t - self.start_s.unwrap_or(t)) * self.freq + 1e-9).floor() as u64;
        if periods > self.periods_done {
            self.periods_done = periods;
            self.whole = Some((self.force.clone(), self.torque.clone(), periods as f64 / self.freq));
        }
    }

    /// The force and torque over the whole periods measured, if any (and the excitation moves).
    pub fn force_summary(&self, spring_n_per_m: f64) -> Option<ForceSummary> {
        let (f, q, measured_s) = self.whole.as_ref()?;
        let amplitude_m = self.amplitude_m;
        if amplitude_m <= 0.0 {
            return None;
        }
        let q = q.summary();
        Some(ForceSummary {
            freq_hz: self.freq,
            amplitude_mm: amplitude_m * 1e3,
            measured_s: *measured_s,
            net: measure::net_force(&f.summary(), amplitude_m, spring_n_per_m),
            torque_mean_nm: q.mean,
            torque_amplitude_nm: q.fundamental_amplitude,
            torque_phase_deg: q.fundamental_phase_rad.to_degrees(),
        })
    }
}

/// An empty log whose whole capacity has been written once, so that filling it in the loop
/// neither faults pages in nor grows the process's resident memory.
fn resident(capacity: usize) -> Vec<PeriodRecord> {
    let mut log = vec![PeriodRecord::default(); capacity];
    log.clear();
    log
}
