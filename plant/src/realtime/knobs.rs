//! The plant's live parameters (`<ns>/parameters/plant`): the excitation's frequency and
//! amplitude, changed at once from a tick boundary with continuous phase (a sine becomes a
//! timeline at its first change), and the safe torque. Their ranges are the checks of their
//! flags for this run: below half the tick rate, within the stroke, within the command limit.

use bridge::params::{ParamSpec, Range};
use bridge_runtime::tuning::Tunable;

use super::SafeTorque;
use super::hold::DriveHold;
use crate::timeline::{self, Segment};
use crate::{Excitation, Params, Plant};

/// The excitation's frequency, Hz (`--freq-hz`).
pub const FREQ_HZ: &str = "freq-hz";
/// The excitation's amplitude, mm (`--amplitude-mm`).
pub const AMPLITUDE_MM: &str = "amplitude-mm";
/// The torque held while the controller is absent or silent, N·m (`--safe-torque-nm`).
pub const SAFE_TORQUE_NM: &str = "safe-torque-nm";
/// Every parameter the plant may serve.
pub const NAMES: [&str; 3] = [FREQ_HZ, AMPLITUDE_MM, SAFE_TORQUE_NM];
/// Room for live changes of the excitation beyond the timeline's own segments: the segments
/// wholly past are dropped at each change, so a change in effect and one new need two.
const LIVE_SEGMENTS: usize = 16;

/// The plant's parameters in a run of `excitation` at `rate_hz`: the excitation's only when it
/// is a sine or a timeline (a chirp, a multi-sine and a step are fixed).
pub fn specs(excitation: &Excitation, rate_hz: f64, params: &Params, command_limit_nm: f64) -> Vec<ParamSpec> {
    let mut specs = Vec::with_capacity(NAMES.len());
    if matches!(excitation, Excitation::Sine { .. } | Excitation::Timeline { .. }) {
        let lowest = *bridge_runtime::cli::EXCITATION_HZ.start();
        specs.push(ParamSpec { name: FREQ_HZ, unit: "Hz", range: Range::Below(lowest, 0.5 * rate_hz) });
        let half_stroke_mm = params.cylinder.stroke_m * 0.5e3;
        specs.push(ParamSpec { name: AMPLITUDE_MM, unit: "mm", range: Range::Closed(0.0, half_stroke_mm) });
    }
    let limit = Range::Closed(-command_limit_nm, command_limit_nm);
    specs.push(ParamSpec { name: SAFE_TORQUE_NM, unit: "N*m", range: limit });
    specs
}

/// The plant's parameters in its loop, and the room their changes need, taken before it runs.
pub(super) struct Knobs {
    specs: Vec<ParamSpec>,
    /// A sine's segments to come, once its first change makes it a timeline.
    spare: Option<Vec<Segment>>,
    period_s: f64,
}

impl Knobs {
    /// The knobs of `specs` on `excitation` ticking every `period_s`: room for the live changes
    /// is made here.
    pub fn new(specs: Vec<ParamSpec>, excitation: &mut Excitation, period_s: f64) -> Self {
        let spare = match excitation {
            Excitation::Sine { .. } => Some(Vec::with_capacity(1 + LIVE_SEGMENTS)),
            Excitation::Timeline { segments, .. } => {
                segments.reserve_exact(LIVE_SEGMENTS);
                None
            }
            _ => None,
        };
        Self { specs, spare, period_s }
    }

    /// The parameters.
    pub fn specs(&self) -> &[ParamSpec] {
        &self.specs
    }
}

/// The plant's parameters as live tuning sees them, between two ticks.
pub(super) struct PlantParams<'a> {
    pub knobs: &'a mut Knobs,
    pub plant: &'a mut Plant,
    pub hold: &'a mut DriveHold,
}

impl PlantParams<'_> {
    /// The excitation's segments, a sine made a timeline first (from the spare room).
    fn segments(&mut self) -> Option<&mut Vec<Segment>> {
        if let Excitation::Sine { amplitude_m, freq_hz } = *self.plant.excitation()
            && let Some(mut segments) = self.knobs.spare.take()
        {
            let period_s = self.knobs.period_s;
            let first = Segment {
                start_tick: 0,
                start_s: 0.0,
                freq_hz: [freq_hz; 2],
                amplitude_m: [amplitude_m; 2],
                ramp_s: 0.0,
                phase_rad: 0.0,
                period_s,
            };
            segments.push(first);
            *self.plant.excitation_mut() = Excitation::Timeline { segments, names: Vec::new() };
        }
        match self.plant.excitation_mut() {
            Excitation::Timeline { segments, .. } => Some(segments),
            _ => None,
        }
    }
}

impl Tunable for PlantParams<'_> {
    fn parameters(&self) -> &[ParamSpec] {
        self.knobs.specs()
    }

    fn parameter(&self, name: &str) -> Option<f64> {
        let (e, t) = (self.plant.excitation(), self.plant.time_s());
        match name {
            FREQ_HZ => Some(e.frequency_hz(t)),
            AMPLITUDE_MM => Some(e.amplitude_at_m(t) * 1e3),
            SAFE_TORQUE_NM => Some(self.hold.safe_torque_nm()),
            _ => None,
        }
    }

    fn set_parameter(&mut self, name: &str, value: f64, tick: u64) -> bool {
        match name {
            FREQ_HZ => self.segments().is_some_and(|s| timeline::cut_in(s, tick, Some(value), None)),
            AMPLITUDE_MM => self.segments().is_some_and(|s| timeline::cut_in(s, tick, None, Some(value * 1e-3))),
            SAFE_TORQUE_NM => {
                self.hold.set_safe(SafeTorque::Fixed(value));
                true
            }
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_changed_live_becomes_a_timeline_from_the_changes_tick() {
        let params = Params::default();
        let mut e = Excitation::Sine { amplitude_m: 0.18e-3, freq_hz: 20.0 };
        let specs = specs(&e, 1000.0, &params, 18.0);
        assert_eq!(specs.iter().map(|s| s.name).collect::<Vec<_>>(), NAMES);
        let mut knobs = Knobs::new(specs, &mut e, 1e-3);
        let (mut plant, mut hold) = (Plant::new(&params, e), DriveHold::new(1e-3, SafeTorque::HoldMean, 10));
        for _ in 0..2850 {
            plant.step(0.0, 1e-3);
        }
        let mut p = PlantParams { knobs: &mut knobs, plant: &mut plant, hold: &mut hold };
        assert!(p.set_parameter(FREQ_HZ, 22.0, 2850) && p.set_parameter(SAFE_TORQUE_NM, -0.5, 2850));
        assert!(matches!(p.plant.excitation(), Excitation::Timeline { segments, .. } if segments.len() == 2));
        p.plant.step(0.0, 1e-3);
        assert_eq!((p.parameter(FREQ_HZ), p.parameter(SAFE_TORQUE_NM)), (Some(22.0), Some(-0.5)));
        assert!(p.parameter(AMPLITUDE_MM).is_some_and(|a| (a - 0.18).abs() < 1e-12));
        // A chirp's frequency is its own: only the safe torque is offered.
        let chirp = Excitation::Chirp { amplitude_m: 1e-4, start_hz: 5.0, end_hz: 30.0, duration_s: 2.0 };
        let names: Vec<_> = super::specs(&chirp, 1000.0, &params, 18.0).iter().map(|s| s.name).collect();
        assert_eq!(names, [SAFE_TORQUE_NM]);
    }
}
