//! The controller under test: what a user of the HIL bridge brings to be tested against the rig.
//!
//! [`Controller::step`] is pure: sample in, command out, no clock and no I/O, so the same code
//! runs in process (tests, lock-step references) and behind the bridge (`controller run`).
//!
//! Modes:
//! - `passive`: a constant torque (0 = motor open circuit; 1 N·m = the paper's preload).
//! - `sine`: T0 + Ta·sin(2π·f·t + φ), t the simulated time the plant stamps on each sample, so
//!   the phase is relative to the test machine's displacement x = X·sin(2π·f·t) (the paper's
//!   common waveform clock). A live change of f keeps the torque's phase continuous, as the
//!   plant's excitation keeps its own: changed at the same tick, the two stay aligned.
//! - `adaptive`: online cancellation of the load-cell force at the excitation frequency
//!   ([`adaptive`]: harmonic control with an identified secondary path, within the drive's
//!   peak, continuous and slew limits).
//!
//! Every mode refuses a sample with a non-finite channel: it holds its last output, flags the
//! command ([`bridge::command_flags::INPUT_REJECTED`]) and counts it. It never sends a
//! non-finite torque.

pub mod adaptive;
pub mod cli;
pub mod fmu;
pub mod law;
pub mod program;
pub mod realtime;

use std::f64::consts::TAU;

use bridge::{Command, SensorSample, command_flags};

pub use adaptive::{Adaptive, AdaptiveConfig, AdaptiveState, SecondaryPath};
pub use law::{ControlLaw, Demand};
pub use program::{Served, serve, serve_args};

/// What the controller does.
#[derive(Debug, Clone, PartialEq)]
pub enum Mode {
    /// Constant torque, N·m.
    Passive {
        /// The torque, N·m.
        torque_nm: f64,
    },
    /// Open-loop sinusoidal torque at the excitation frequency.
    Sine {
        /// Mean torque T0, N·m.
        mean_nm: f64,
        /// Amplitude Ta, N·m.
        amplitude_nm: f64,
        /// Frequency f, Hz.
        freq_hz: f64,
        /// Phase φ relative to the displacement, degrees.
        phase_deg: f64,
    },
    /// Adaptive cancellation of the force at the excitation frequency.
    Adaptive(AdaptiveConfig),
}

impl Mode {
    /// The mode's name, as the command line spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Mode::Passive { .. } => "passive",
            Mode::Sine { .. } => "sine",
            Mode::Adaptive(_) => "adaptive",
        }
    }

    /// Checks the numbers.
    pub fn validate(&self) -> Result<(), ModeError> {
        match self {
            Mode::Passive { torque_nm } => ModeError::check("torque_nm", *torque_nm, torque_nm.is_finite(), "finite"),
            Mode::Sine { mean_nm, amplitude_nm, freq_hz, phase_deg } => {
                for (field, v) in [("mean_nm", mean_nm), ("amplitude_nm", amplitude_nm), ("phase_deg", phase_deg)] {
                    ModeError::check(field, *v, v.is_finite(), "finite")?;
                }
                ModeError::check("freq_hz", *freq_hz, freq_hz.is_finite() && *freq_hz > 0.0, "positive and finite")
            }
            Mode::Adaptive(cfg) => cfg.validate(),
        }
    }
}

/// A number of a [`Mode`] out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}` must be {rule}, got {value}")]
pub struct ModeError {
    /// The field of the mode.
    pub field: &'static str,
    /// What it must be.
    pub rule: &'static str,
    /// What it was.
    pub value: f64,
}

impl ModeError {
    /// `Ok` when `ok`, else this error.
    pub fn check(field: &'static str, value: f64, ok: bool, rule: &'static str) -> Result<(), Self> {
        if ok { Ok(()) } else { Err(Self { field, rule, value }) }
    }
}

/// The controller: a mode and the little state every mode needs.
#[derive(Debug, Clone)]
pub struct Controller {
    mode: Mode,
    adaptive: Option<Adaptive>,
    last_torque_nm: f64,
    inputs_rejected: u64,
    /// A live change of sine's frequency, Hz, taken at the next sample's time.
    sine_retune_hz: Option<f64>,
    /// What sine's phase has gained by live changes of its frequency, rad (kept continuous).
    sine_offset_rad: f64,
}

/// Whether every channel of a sample and its time are finite (the input check of every law).
pub(crate) fn sample_is_finite(s: &SensorSample) -> bool {
    s.sim_time_s.is_finite() && s.channels.as_array().iter().all(|v| v.is_finite())
}

impl Controller {
    /// A controller in `mode` whose output before the first sample is 0 N·m.
    pub fn new(mode: Mode) -> Self {
        let adaptive = match &mode {
            Mode::Adaptive(cfg) => Some(Adaptive::new(cfg.clone())),
            _ => None,
        };
        Self { mode, adaptive, last_torque_nm: 0.0, inputs_rejected: 0, sine_retune_hz: None, sine_offset_rad: 0.0 }
    }

    /// The adaptive controller's state, in adaptive mode.
    pub fn adaptive_state(&self) -> Option<AdaptiveState> {
        self.adaptive.as_ref().map(Adaptive::state)
    }

    /// The adaptive law, in adaptive mode.
    pub(crate) fn adaptive(&self) -> Option<&Adaptive> {
        self.adaptive.as_ref()
    }

    /// The adaptive law, in adaptive mode, to tune.
    pub(crate) fn adaptive_mut(&mut self) -> Option<&mut Adaptive> {
        self.adaptive.as_mut()
    }

    /// The passive law's torque, to tune (None in another mode).
    pub(crate) fn passive_torque_mut(&mut self) -> Option<&mut f64> {
        match &mut self.mode {
            Mode::Passive { torque_nm } => Some(torque_nm),
            _ => None,
        }
    }

    /// Sets the sine law's `i`th number (nothing in another mode): mean, amplitude, phase or
    /// frequency, in [`law::SINE`]'s order. A new frequency takes effect at the next sample,
    /// its phase continuous at that sample's time (the tick the plant's own changes take).
    pub(crate) fn set_sine(&mut self, i: usize, value: f64) {
        if let Mode::Sine { mean_nm, amplitude_nm, phase_deg, .. } = &mut self.mode {
            match i {
                0 => *mean_nm = value,
                1 => *amplitude_nm = value,
                2 => *phase_deg = value,
                _ => self.sine_retune_hz = Some(value),
            }
        }
    }

    /// The sine law's frequency, Hz, a live change included (None in another mode).
    pub(crate) fn sine_freq_hz(&self) -> Option<f64> {
        match self.mode {
            Mode::Sine { freq_hz, .. } => Some(self.sine_retune_hz.unwrap_or(freq_hz)),
            _ => None,
        }
    }

    /// Takes a live change of sine's frequency at `t`, s: the phase there is kept.
    fn retune_sine(&mut self, t: f64) {
        if let (Mode::Sine { freq_hz, .. }, Some(new_hz)) = (&mut self.mode, self.sine_retune_hz.take()) {
            let gained = TAU * (*freq_hz - new_hz) * t;
            self.sine_offset_rad = (self.sine_offset_rad + gained).rem_euclid(TAU);
            *freq_hz = new_hz;
        }
    }

    /// The mode.
    pub fn mode(&self) -> &Mode {
        &self.mode
    }

    /// Samples refused so far.
    pub fn inputs_rejected(&self) -> u64 {
        self.inputs_rejected
    }

    /// Answers one sample. The command's `seq` and time stamps are the transport's to fill.
    pub fn step(&mut self, sample: &SensorSample) -> Command {
        let mut flags = 0;
        let torque = if sample_is_finite(sample) {
            let t = sample.sim_time_s;
            self.retune_sine(t);
            let demand = match (&self.mode, &mut self.adaptive) {
                (Mode::Passive { torque_nm }, _) => *torque_nm,
                (Mode::Sine { mean_nm, amplitude_nm, freq_hz, phase_deg }, _) => {
                    let phase = TAU * freq_hz * t + phase_deg.to_radians() + self.sine_offset_rad;
                    mean_nm + amplitude_nm * phase.sin()
                }
                (Mode::Adaptive(_), Some(a)) => {
                    let (demand, limited) = a.step(sample);
                    if limited {
                        flags |= command_flags::OUTPUT_LIMITED;
                    }
                    demand
                }
                (Mode::Adaptive(_), None) => self.last_torque_nm,
            };
            if demand.is_finite() {
                demand
            } else {
                flags |= command_flags::OUTPUT_LIMITED;
                self.last_torque_nm
            }
        } else {
            self.inputs_rejected += 1;
            flags |= command_flags::INPUT_REJECTED;
            self.last_torque_nm
        };
        self.last_torque_nm = torque;
        Command { answers_seq: sample.seq, torque_demand_nm: torque, flags, ..Command::default() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(seq: u64, t: f64) -> SensorSample {
        SensorSample { seq, sim_time_s: t, ..SensorSample::default() }
    }

    #[test]
    fn passive_holds_its_torque() {
        let mut c = Controller::new(Mode::Passive { torque_nm: 1.0 });
        for k in 0..10 {
            let cmd = c.step(&sample(k, k as f64 * 1e-4));
            assert_eq!(cmd.torque_demand_nm, 1.0);
            assert_eq!(cmd.answers_seq, k);
            assert_eq!(cmd.flags, 0);
        }
    }

    #[test]
    fn sine_follows_the_shared_clock() {
        let mut c = Controller::new(Mode::Sine { mean_nm: 1.0, amplitude_nm: 0.5, freq_hz: 20.0, phase_deg: 90.0 });
        assert!((c.step(&sample(0, 0.0)).torque_demand_nm - 1.5).abs() < 1e-12);
        assert!((c.step(&sample(1, 0.025)).torque_demand_nm - 0.5).abs() < 1e-12);
    }

    #[test]
    fn non_finite_samples_are_refused_and_the_last_output_held() {
        let mut c = Controller::new(Mode::Sine { mean_nm: 1.0, amplitude_nm: 0.5, freq_hz: 20.0, phase_deg: 0.0 });
        let good = c.step(&sample(0, 0.01)).torque_demand_nm;
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut s = sample(1, 0.02);
            s.channels.p1_pa = bad;
            let cmd = c.step(&s);
            assert_eq!(cmd.torque_demand_nm, good);
            assert_eq!(cmd.flags, command_flags::INPUT_REJECTED);
            let mut s = sample(2, bad);
            s.sim_time_s = bad;
            assert!(c.step(&s).torque_demand_nm.is_finite());
        }
        assert_eq!(c.inputs_rejected(), 6);
        assert!(Mode::Sine { mean_nm: 1.0, amplitude_nm: f64::NAN, freq_hz: 20.0, phase_deg: 0.0 }.validate().is_err());
    }
}
