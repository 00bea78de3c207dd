//! What the plant measures while it runs: the transmitted force and the applied torque over
//! whole periods after settling (the run's [`ForceSummary`]) and period by period
//! (`periods.csv`). Preallocated: pushing a tick allocates nothing.

use bridge::summary::{ForceSummary, PeriodRecord};

use crate::measure::{self, Harmonic};

/// How close to zero a displacement sample counts as on the zero crossing, m (far above the
/// rounding of x = X·sin(2πft), far below one tick's travel).
const CROSSING_M: f64 = 1e-12;

/// Measures the transmitted force and the applied torque: over whole periods after settling
/// (restarted when the excitation frequency changes), and period by period. Preallocated.
pub(super) struct ForceRecorder {
    settle_s: f64,
    pub freq: f64,
    force: Harmonic,
    torque: Harmonic,
    start_s: Option<f64>,
    pub whole: Option<(Harmonic, Harmonic, f64)>,
    periods_done: u64,
    period_force: Harmonic,
    period_torque: Harmonic,
    last_x: f64,
    last_crossing_s: Option<f64>,
    pub log: Vec<PeriodRecord>,
    pub dropped: u64,
}

impl ForceRecorder {
    pub fn new(settle_s: f64, freq: f64, capacity: usize) -> Self {
        let f = freq.max(1e-9);
        Self {
            settle_s,
            freq: f,
            force: Harmonic::new(f),
            torque: Harmonic::new(f),
            start_s: None,
            whole: None,
            periods_done: 0,
            period_force: Harmonic::new(f),
            period_torque: Harmonic::new(f),
            last_x: 0.0,
            last_crossing_s: None,
            log: resident(capacity),
            dropped: 0,
        }
    }

    /// `torque` was held over the tick ending at `t`, of length `dt`: it is placed at the tick's
    /// start, where the controller's demand for it was evaluated, so its phase is the demand's.
    #[inline]
    pub fn push(&mut self, t: f64, dt: f64, x: f64, freq_now: f64, force: f64, torque: f64) {
        // Period by period, between upward zero crossings of x. A sample that falls on the
        // crossing reads ±1e-20 m or so: within CROSSING_M it is the crossing (else rounding
        // would make one period a tick long and the next a tick short, and their fundamentals
        // leak the force's harmonics).
        if self.last_x < -CROSSING_M && x >= -CROSSING_M {
            if let Some(last) = self.last_crossing_s {
                let (f, q) = (self.period_force.summary(), self.period_torque.summary());
                let record = PeriodRecord {
                    end_s: t,
                    freq_hz: 1.0 / (t - last),
                    force_fundamental_n: f.fundamental_amplitude,
                    force_rms_n: f.rms,
                    torque_mean_nm: q.mean,
                    torque_amplitude_nm: q.fundamental_amplitude,
                };
                if self.log.len() < self.log.capacity() {
                    self.log.push(record);
                } else {
                    self.dropped += 1;
                }
            }
            self.last_crossing_s = Some(t);
            self.period_force = Harmonic::new(freq_now.max(1e-9));
            self.period_torque = Harmonic::new(freq_now.max(1e-9));
        }
        self.last_x = x;
        self.period_force.push(t, force);
        self.period_torque.push(t - dt, torque);
        // Whole periods after settling, at one frequency.
        if t <= self.settle_s {
            return;
        }
        if freq_now != self.freq || self.start_s.is_none() {
            self.freq = freq_now.max(1e-9);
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
    pub fn force_summary(&self, amplitude_m: f64, spring_n_per_m: f64) -> Option<ForceSummary> {
        let (f, q, measured_s) = self.whole.as_ref()?;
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
