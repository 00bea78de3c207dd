//! The seam between the bench and the controller under test: a control law sees each sensor
//! sample and answers with a torque demand. The runner ([`crate::realtime::run`], or
//! [`crate::serve`] for a whole program) does everything else: handshake, numbering, stamps,
//! accounting, signals, summary and histograms.

use bridge::params::ParamSpec;
use bridge::{SensorSample, command_flags, sensor_flags};

/// What a control law answers to one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    /// Torque demand to the drive, N·m.
    pub torque_nm: f64,
    /// [`command_flags`] bits the law raises: [`command_flags::OUTPUT_LIMITED`] when it limited
    /// its own output, [`command_flags::INPUT_REJECTED`] when it refused the sample (other bits
    /// are the runner's and are cleared).
    pub flags: u32,
}

impl Demand {
    /// A torque demand with no flags.
    pub fn torque(torque_nm: f64) -> Self {
        Self { torque_nm, flags: 0 }
    }
}

/// A control law: the device under test. It may keep state between samples; it sees every
/// sample it answers, in order, and only finite ones (the runner refuses a sample with a
/// non-finite channel or an unknown flag bit, holds the last torque and counts it). A non-finite demand is never sent:
/// the runner holds the last torque instead and flags the command
/// [`command_flags::OUTPUT_LIMITED`].
pub trait ControlLaw {
    /// Answers one sensor sample.
    fn step(&mut self, sample: &SensorSample) -> Demand;

    /// The law's name, as the summary's `mode` gives it.
    fn name(&self) -> &str {
        "custom"
    }

    /// A plant run begins: its first handshake came (before its first sample). A law that keeps
    /// state across samples may reset it here.
    fn run_started(&mut self) {}

    /// The plant run ended: its end-of-run marker came, or the runner stops within a run (a
    /// signal, the plant found gone).
    fn run_ended(&mut self) {}

    /// The parameters live tuning may change (`hil tune`), each with its unit and range; none
    /// by default.
    fn parameters(&self) -> &[ParamSpec] {
        &[]
    }

    /// A parameter's value now.
    fn parameter(&self, _name: &str) -> Option<f64> {
        None
    }

    /// Sets a parameter to `value`, which the runner has checked against its range; called
    /// between two samples, never within a step.
    fn set_parameter(&mut self, _name: &str, _value: f64) {}

    /// Why the law cannot go on (a fatal status of an FMU): the runner ends the run with this
    /// error after the answer it just sent. Asked after each answer: it must not allocate
    /// while the law can go on. None by default.
    fn failure(&self) -> Option<String> {
        None
    }

    /// The errors of a law that runs foreign code (an FMU's failed steps), counted, and the
    /// last in words: the summary's `fmu_errors` and `fmu_last_error`. None by default.
    fn errors(&self) -> (u64, Option<String>) {
        (0, None)
    }
}

/// A law as live tuning sees it (its parameters; the tick is the sample's, the law's to ignore).
pub(crate) struct LawParams<'a, L: ?Sized>(pub &'a mut L);

impl<L: ControlLaw + ?Sized> bridge_runtime::tuning::Tunable for LawParams<'_, L> {
    fn parameters(&self) -> &[ParamSpec] {
        self.0.parameters()
    }

    fn parameter(&self, name: &str) -> Option<f64> {
        self.0.parameter(name)
    }

    fn set_parameter(&mut self, name: &str, value: f64, _tick: u64) -> bool {
        self.0.set_parameter(name, value);
        true
    }
}

/// What live tuning may change of the passive law: its constant torque, `--mean-torque-nm`
/// (finite; the plant refuses beyond its command limit).
const PASSIVE: [ParamSpec; 1] = [ParamSpec { name: "mean-torque-nm", unit: "N*m", range: FINITE }];

/// What live tuning may change of the sine law: its flags' numbers (finite; the frequency
/// positive), in [`crate::Controller::set_sine`]'s order.
pub(crate) const SINE: [ParamSpec; 4] = [
    ParamSpec { name: "mean-torque-nm", unit: "N*m", range: FINITE },
    ParamSpec { name: "torque-amplitude-nm", unit: "N*m", range: FINITE },
    ParamSpec { name: "torque-phase-deg", unit: "deg", range: FINITE },
    ParamSpec { name: "torque-freq-hz", unit: "Hz", range: bridge::params::Range::Positive },
];

/// Any finite number.
const FINITE: bridge::params::Range = bridge::params::Range::Closed(f64::NEG_INFINITY, f64::INFINITY);

/// The runner's guard around a law: the input and output checks every law gets.
#[derive(Debug, Default)]
pub(crate) struct Guard {
    last_torque_nm: f64,
    /// Samples refused (a non-finite channel, an unknown flag bit), never shown to the law.
    pub inputs_rejected: u64,
    /// Non-finite demands refused (the last torque sent instead).
    pub demands_refused: u64,
}

impl Guard {
    /// The law's answer to `sample`, checked.
    #[inline]
    pub fn answer(&mut self, law: &mut impl ControlLaw, sample: &SensorSample) -> Demand {
        if !crate::sample_is_finite(sample) || sample.flags & !sensor_flags::KNOWN != 0 {
            self.inputs_rejected += 1;
            return Demand { torque_nm: self.last_torque_nm, flags: command_flags::INPUT_REJECTED };
        }
        let d = law.step(sample);
        let flags = d.flags & (command_flags::INPUT_REJECTED | command_flags::OUTPUT_LIMITED);
        if d.torque_nm.is_finite() {
            self.last_torque_nm = d.torque_nm;
            Demand { torque_nm: d.torque_nm, flags }
        } else {
            self.demands_refused += 1;
            Demand { torque_nm: self.last_torque_nm, flags: flags | command_flags::OUTPUT_LIMITED }
        }
    }
}

impl ControlLaw for crate::Controller {
    fn step(&mut self, sample: &SensorSample) -> Demand {
        let c = crate::Controller::step(self, sample);
        Demand { torque_nm: c.torque_demand_nm, flags: c.flags }
    }

    fn name(&self) -> &str {
        self.mode().name()
    }

    fn parameters(&self) -> &[ParamSpec] {
        match (self.mode(), self.adaptive()) {
            (crate::Mode::Passive { .. }, _) => &PASSIVE,
            (crate::Mode::Sine { .. }, _) => &SINE,
            (_, Some(a)) => a.parameters(),
            _ => &[],
        }
    }

    fn parameter(&self, name: &str) -> Option<f64> {
        match self.mode() {
            crate::Mode::Passive { torque_nm } => (name == PASSIVE[0].name).then_some(*torque_nm),
            crate::Mode::Sine { mean_nm, amplitude_nm, phase_deg, .. } => {
                let i = SINE.iter().position(|p| p.name == name)?;
                Some([*mean_nm, *amplitude_nm, *phase_deg, self.sine_freq_hz()?][i])
            }
            _ => self.adaptive().and_then(|a| a.parameter(name)),
        }
    }

    fn set_parameter(&mut self, name: &str, value: f64) {
        match self.mode() {
            crate::Mode::Passive { .. } if name == PASSIVE[0].name => {
                if let Some(torque_nm) = self.passive_torque_mut() {
                    *torque_nm = value;
                }
            }
            crate::Mode::Sine { .. } => {
                if let Some(i) = SINE.iter().position(|p| p.name == name) {
                    self.set_sine(i, value);
                }
            }
            _ => {
                if let Some(a) = self.adaptive_mut() {
                    a.set_parameter(name, value);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Wild(f64);

    impl ControlLaw for Wild {
        fn step(&mut self, _: &SensorSample) -> Demand {
            Demand { torque_nm: self.0, flags: u32::MAX }
        }
    }

    #[test]
    fn the_guard_refuses_bad_input_and_never_passes_a_non_finite_demand() {
        let mut g = Guard::default();
        let good = SensorSample { sim_time_s: 0.1, ..SensorSample::default() };
        let d = g.answer(&mut Wild(0.5), &good);
        assert_eq!(d, Demand { torque_nm: 0.5, flags: command_flags::INPUT_REJECTED | command_flags::OUTPUT_LIMITED });
        let d = g.answer(&mut Wild(f64::NAN), &good);
        assert_eq!(d.torque_nm, 0.5, "the last torque is held");
        assert_ne!(d.flags & command_flags::OUTPUT_LIMITED, 0);
        assert_eq!(d.flags & command_flags::HANDSHAKE, 0, "the runner's bits are cleared");
        assert_eq!(g.demands_refused, 1);
        let mut bad = good;
        bad.channels.p1_pa = f64::INFINITY;
        assert_eq!(g.answer(&mut Wild(3.0), &bad), Demand { torque_nm: 0.5, flags: command_flags::INPUT_REJECTED });
        assert_eq!(g.inputs_rejected, 1);
        let unknown = SensorSample { flags: 1 << 20, ..good };
        assert_eq!(g.answer(&mut Wild(3.0), &unknown), Demand { torque_nm: 0.5, flags: command_flags::INPUT_REJECTED });
        assert_eq!(g.inputs_rejected, 2);
    }

    #[test]
    fn our_laws_tune_their_preload_within_its_range() {
        let sample = SensorSample { sim_time_s: 0.1, ..SensorSample::default() };
        let mut passive = crate::Controller::new(crate::Mode::Passive { torque_nm: 1.0 });
        assert_eq!(passive.parameters().iter().map(|p| p.name).collect::<Vec<_>>(), ["mean-torque-nm"]);
        passive.set_parameter("mean-torque-nm", -0.5);
        assert_eq!(
            (passive.parameter("mean-torque-nm"), ControlLaw::step(&mut passive, &sample).torque_nm),
            (Some(-0.5), -0.5)
        );
        let mut adaptive = crate::Controller::new(crate::Mode::Adaptive(crate::AdaptiveConfig::default()));
        let specs = adaptive.parameters();
        assert_eq!(specs.iter().map(|p| p.name).collect::<Vec<_>>(), ["gain", "identification", "mean-torque-nm"]);
        assert_eq!(specs[2].range.check(2.1), Err("must be within (-2.1, 2.1)".into()));
        adaptive.set_parameter("mean-torque-nm", 1.5);
        assert_eq!(adaptive.parameter("mean-torque-nm"), Some(1.5));
    }

    #[test]
    fn the_sine_law_tunes_its_numbers_and_a_new_frequency_keeps_its_phase() {
        let at = |t: f64| SensorSample { sim_time_s: t, ..SensorSample::default() };
        let sine = crate::Mode::Sine { mean_nm: 1.0, amplitude_nm: 0.5, freq_hz: 20.0, phase_deg: 0.0 };
        let mut law = crate::Controller::new(sine);
        let names: Vec<_> = law.parameters().iter().map(|p| p.name).collect();
        assert_eq!(names, ["mean-torque-nm", "torque-amplitude-nm", "torque-phase-deg", "torque-freq-hz"]);
        assert_eq!(law.parameters()[3].range.check(0.0), Err("must be positive and finite".into()));
        law.set_parameter("torque-amplitude-nm", 2.0);
        law.set_parameter("torque-phase-deg", 90.0);
        law.set_parameter("mean-torque-nm", 0.5);
        // At t = 0.1 s, 2 whole periods of 20 Hz: sin(90°) = 1.
        assert!((ControlLaw::step(&mut law, &at(0.1)).torque_nm - 2.5).abs() < 1e-12);
        // 25 Hz from the next sample (t = 0.101 s) on: there the phase is 20 Hz's (7.2° + 90°),
        // not 25 Hz's (909° + 90°), and 1 ms later it has grown by 25 Hz's 1 ms (9°).
        law.set_parameter("torque-freq-hz", 25.0);
        assert_eq!(law.parameter("torque-freq-hz"), Some(25.0));
        for (t, deg) in [(0.101, 97.2), (0.102, 106.2)] {
            let expected = 0.5 + 2.0 * f64::to_radians(deg).sin();
            assert!((ControlLaw::step(&mut law, &at(t)).torque_nm - expected).abs() < 1e-9, "at {t} s");
        }
        law.set_parameter("unknown", 3.0);
        assert_eq!((law.parameter("unknown"), law.parameter("mean-torque-nm")), (None, Some(0.5)));
    }
}
