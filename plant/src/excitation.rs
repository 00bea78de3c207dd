//! The test machine's imposed displacement x(t) (the Instron's position control).

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::timeline;

/// One sinusoidal component of a multi-sine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tone {
    /// Amplitude, m.
    pub amplitude_m: f64,
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Phase, rad: the component is amplitude·sin(2π·f·t + phase).
    pub phase_rad: f64,
}

/// The displacement the test machine imposes on the rig.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Excitation {
    /// x = 0.
    Still,
    /// x = X·sin(2π·f·t), the paper's excitation.
    Sine {
        /// X, m.
        amplitude_m: f64,
        /// f, Hz.
        freq_hz: f64,
    },
    /// A sum of sines (the tones are fixed when the excitation is built).
    MultiSine {
        /// The components.
        tones: Vec<Tone>,
    },
    /// A linear chirp from `start_hz` to `end_hz` over `duration_s`, then a sine at `end_hz`
    /// with continuous phase.
    Chirp {
        /// Amplitude, m.
        amplitude_m: f64,
        /// Frequency at t = 0, Hz.
        start_hz: f64,
        /// Frequency at t = duration, Hz.
        end_hz: f64,
        /// Sweep time, s.
        duration_s: f64,
    },
    /// A sine whose frequency steps from `freq_hz` to `then_hz` at `at_s`, with continuous
    /// phase (a change of rotor speed).
    SineStep {
        /// Amplitude, m.
        amplitude_m: f64,
        /// Frequency before the step, Hz.
        freq_hz: f64,
        /// Frequency after the step, Hz.
        then_hz: f64,
        /// Time of the step, s.
        at_s: f64,
    },
    /// A sine whose frequency and amplitude change as a timeline says, with continuous phase,
    /// each change from a tick boundary ([`crate::timeline`]).
    Timeline {
        /// The built segments, the first from t = 0, then one per change.
        segments: Vec<timeline::Segment>,
        /// The changes' names (for the segments after the first), as the file gives them.
        names: Vec<Option<String>>,
    },
    /// A line through `position_m` at `from_s`: the test machine driven from outside, a step
    /// at a time (the plant FMU's position input, held to first order over each step).
    Line {
        /// x at `from_s`, m.
        position_m: f64,
        /// ẋ, m/s.
        velocity_m_per_s: f64,
        /// When x is `position_m`, s.
        from_s: f64,
    },
}

impl Excitation {
    /// Displacement x (m) and velocity ẋ (m/s) at time `t` (s).
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64) {
        match self {
            Excitation::Still => (0.0, 0.0),
            Excitation::Sine { amplitude_m, freq_hz } => {
                let w = TAU * freq_hz;
                let (s, c) = (w * t).sin_cos();
                (amplitude_m * s, amplitude_m * w * c)
            }
            Excitation::MultiSine { tones } => tones.iter().fold((0.0, 0.0), |(x, v), tone| {
                let w = TAU * tone.freq_hz;
                let (s, c) = (w * t + tone.phase_rad).sin_cos();
                (x + tone.amplitude_m * s, v + tone.amplitude_m * w * c)
            }),
            Excitation::Chirp { amplitude_m, start_hz, end_hz, duration_s } => {
                // Phase 2π(f0·t + (f1 - f0)·t²/(2T)) while sweeping, then continuous at f1.
                let rate = (end_hz - start_hz) / duration_s;
                let (phase, freq) = if t < *duration_s {
                    (TAU * (start_hz * t + 0.5 * rate * t * t), start_hz + rate * t)
                } else {
                    let p_end = TAU * (start_hz * duration_s + 0.5 * rate * duration_s * duration_s);
                    (p_end + TAU * end_hz * (t - duration_s), *end_hz)
                };
                let (s, c) = phase.sin_cos();
                (amplitude_m * s, amplitude_m * TAU * freq * c)
            }
            Excitation::SineStep { amplitude_m, freq_hz, then_hz, at_s } => {
                let (phase, freq) = if t < *at_s {
                    (TAU * freq_hz * t, *freq_hz)
                } else {
                    (TAU * (freq_hz * at_s + then_hz * (t - at_s)), *then_hz)
                };
                let (s, c) = phase.sin_cos();
                (amplitude_m * s, amplitude_m * TAU * freq * c)
            }
            Excitation::Timeline { segments, .. } => timeline::eval(segments, t),
            Excitation::Line { position_m, velocity_m_per_s, from_s } => {
                (position_m + velocity_m_per_s * (t - from_s), *velocity_m_per_s)
            }
        }
    }

    /// The displacements at `t0`, `t0 + step`, ..., `t0 + points·step` in turn (the points a
    /// tick's substeps need).
    #[inline]
    pub fn samples(&self, t0: f64, step: f64, points: u32) -> Samples<'_> {
        // A steady sine's phasor turns by ω·step a point: two sin_cos a tick, not one a point.
        let rotor = match self {
            Excitation::Sine { amplitude_m, freq_hz } => Some(Rotor::new(
                timeline::Span {
                    phase_rad: TAU * freq_hz * t0,
                    freq_hz: *freq_hz,
                    chirp_hz_per_s: 0.0,
                    amplitude_m: *amplitude_m,
                    amplitude_rate_m_per_s: 0.0,
                },
                step,
                None,
            )),
            // A timeline within a segment, steady or in its ramp: the same, the turn itself
            // turning in a chirp (three sin_cos a tick).
            Excitation::Timeline { segments, .. } => timeline::span(segments, t0, t0 + f64::from(points) * step)
                .map(|span| Rotor::new(span, step, Some(points))),
            _ => None,
        };
        Samples { excitation: self, t0, step, i: 0, rotor }
    }

    /// The (largest) displacement amplitude, m.
    pub fn amplitude_m(&self) -> f64 {
        match self {
            Excitation::Still => 0.0,
            Excitation::Sine { amplitude_m, .. }
            | Excitation::Chirp { amplitude_m, .. }
            | Excitation::SineStep { amplitude_m, .. } => *amplitude_m,
            Excitation::MultiSine { tones } => tones.iter().map(|t| t.amplitude_m).fold(0.0, f64::max),
            Excitation::Timeline { segments, .. } => segments.iter().flat_map(|s| s.amplitude_m).fold(0.0, f64::max),
            Excitation::Line { position_m, .. } => position_m.abs(),
        }
    }

    /// The displacement amplitude at time `t`, m (the largest tone's of a multi-sine).
    pub fn amplitude_at_m(&self, t: f64) -> f64 {
        match self {
            Excitation::Timeline { segments, .. } => timeline::amplitude_m(segments, t),
            _ => self.amplitude_m(),
        }
    }

    /// The highest frequency it reaches, Hz.
    pub fn max_frequency_hz(&self) -> f64 {
        match self {
            Excitation::Still | Excitation::Line { .. } => 0.0,
            Excitation::Sine { freq_hz, .. } => *freq_hz,
            Excitation::MultiSine { tones } => tones.iter().map(|t| t.freq_hz).fold(0.0, f64::max),
            Excitation::Chirp { start_hz, end_hz, .. } => start_hz.max(*end_hz),
            Excitation::SineStep { freq_hz, then_hz, .. } => freq_hz.max(*then_hz),
            Excitation::Timeline { segments, .. } => segments.iter().flat_map(|s| s.freq_hz).fold(0.0, f64::max),
        }
    }

    /// The excitation frequency at time `t`, Hz (the lowest tone of a multi-sine; 0 when still).
    pub fn frequency_hz(&self, t: f64) -> f64 {
        match self {
            Excitation::Still | Excitation::Line { .. } => 0.0,
            Excitation::Sine { freq_hz, .. } => *freq_hz,
            Excitation::MultiSine { tones } => tones.iter().map(|t| t.freq_hz).fold(f64::INFINITY, f64::min),
            Excitation::Chirp { start_hz, end_hz, duration_s, .. } => {
                start_hz + (end_hz - start_hz) * (t / duration_s).min(1.0)
            }
            Excitation::SineStep { freq_hz, then_hz, at_s, .. } => {
                if t < *at_s {
                    *freq_hz
                } else {
                    *then_hz
                }
            }
            Excitation::Timeline { segments, .. } => timeline::frequency_hz(segments, t),
        }
    }
}

/// A sine's phasor, turned a step at a time; in a chirp the turn turns too (the phase's second
/// difference is constant), and a ramped amplitude grows by a constant step.
#[derive(Debug, Clone, Copy)]
struct Rotor {
    amplitude_m: f64,
    s: f64,
    c: f64,
    ds: f64,
    dc: f64,
    /// The turn's own turn (0 and 1 steady), and the amplitude's step, m.
    es: f64,
    ec: f64,
    amplitude_step_m: f64,
    /// A timeline's: the frequency at the last point, Hz, and the amplitude's rate, m/s (the
    /// velocity there, [`Samples::end`]); none for a plain sine.
    end: Option<(f64, f64)>,
}

impl Rotor {
    /// Over `span`, a point every `step` s: φ(τ) = φ0 + 2π(f τ + k τ²/2), so the first turn is
    /// 2π(f h + k h²/2) and each turn is 2π k h² more than the last.
    fn new(span: timeline::Span, step: f64, points: Option<u32>) -> Self {
        let k = span.chirp_hz_per_s;
        let (s, c) = span.phase_rad.sin_cos();
        let (ds, dc) = (TAU * (span.freq_hz * step + 0.5 * k * step * step)).sin_cos();
        let (es, ec) = turn_of_turn(TAU * k * step * step);
        let amplitude_step_m = span.amplitude_rate_m_per_s * step;
        let end = points.map(|n| (span.freq_hz + k * step * f64::from(n), span.amplitude_rate_m_per_s));
        Rotor { amplitude_m: span.amplitude_m, s, c, ds, dc, es, ec, amplitude_step_m, end }
    }
}

/// sin and cos of a chirp's turn of turn ε = 2π k h²: a tiny angle at a tick's steps, where the
/// series is exact to double precision (no sin_cos a tick).
#[inline]
fn turn_of_turn(e: f64) -> (f64, f64) {
    if e == 0.0 {
        (0.0, 1.0)
    } else if e.abs() < 1e-4 {
        let e2 = e * e;
        (e * (1.0 - e2 / 6.0), 1.0 - 0.5 * e2 * (1.0 - e2 / 12.0))
    } else {
        e.sin_cos()
    }
}

/// The displacements of [`Excitation::samples`].
#[derive(Debug, Clone)]
pub struct Samples<'a> {
    excitation: &'a Excitation,
    t0: f64,
    step: f64,
    i: u32,
    rotor: Option<Rotor>,
}

impl Samples<'_> {
    /// The displacement at `t0`, m.
    #[inline]
    pub fn first(&self) -> f64 {
        match &self.rotor {
            Some(r) => r.amplitude_m * r.s,
            None => self.excitation.eval(self.t0).0,
        }
    }

    /// A timeline's displacement (m) and velocity (m/s) at the last point, once every point
    /// was taken, from the turned phasor: no lookup of its segment, no sin_cos (none: evaluate).
    #[inline]
    pub fn end(&self) -> Option<(f64, f64)> {
        let r = self.rotor.as_ref()?;
        let (freq_hz, amplitude_rate) = r.end?;
        Some((r.amplitude_m * r.s, amplitude_rate * r.s + r.amplitude_m * TAU * freq_hz * r.c))
    }

    /// The displacement one step further than the last, m.
    #[inline]
    pub fn advance(&mut self) -> f64 {
        self.i += 1;
        match &mut self.rotor {
            Some(r) => {
                (r.s, r.c) = (r.s * r.dc + r.c * r.ds, r.c * r.dc - r.s * r.ds);
                if r.es != 0.0 || r.amplitude_step_m != 0.0 {
                    (r.ds, r.dc) = (r.ds * r.ec + r.dc * r.es, r.dc * r.ec - r.ds * r.es);
                    r.amplitude_m += r.amplitude_step_m;
                }
                r.amplitude_m * r.s
            }
            None => self.excitation.eval(self.t0 + f64::from(self.i) * self.step).0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn velocity_is_the_derivative_of_position() {
        let cases = [
            Excitation::Sine { amplitude_m: 0.18e-3, freq_hz: 20.0 },
            Excitation::MultiSine {
                tones: vec![
                    Tone { amplitude_m: 1e-4, freq_hz: 20.0, phase_rad: 0.3 },
                    Tone { amplitude_m: 2e-5, freq_hz: 40.0, phase_rad: -1.0 },
                ],
            },
            Excitation::Chirp { amplitude_m: 1e-4, start_hz: 5.0, end_hz: 30.0, duration_s: 2.0 },
            Excitation::SineStep { amplitude_m: 1e-4, freq_hz: 20.0, then_hz: 18.0, at_s: 1.0 },
        ];
        for e in &cases {
            for t in [0.013, 0.77, 1.5, 2.6] {
                let h = 1e-7;
                let numeric = (e.eval(t + h).0 - e.eval(t - h).0) / (2.0 * h);
                let (_, v) = e.eval(t);
                assert!((numeric - v).abs() <= 1e-6 * v.abs().max(1e-3), "{e:?} at {t}: {numeric} vs {v}");
            }
        }
    }

    #[test]
    fn a_tiny_turns_series_is_its_sin_and_cos() {
        for e in [1e-12, -3e-9, 7e-7, 9.9e-5, 2e-3] {
            let ((s, c), (es, ec)) = (turn_of_turn(e), f64::sin_cos(e));
            assert!((s - es).abs() <= 1e-18 + 1e-16 * es.abs() && (c - ec).abs() <= 2e-16, "{e}: {s} {c}");
        }
        assert_eq!(turn_of_turn(0.0), (0.0, 1.0));
    }

    #[test]
    fn chirp_and_step_are_phase_continuous() {
        let c = Excitation::Chirp { amplitude_m: 1.0, start_hz: 5.0, end_hz: 30.0, duration_s: 2.0 };
        let s = Excitation::SineStep { amplitude_m: 1.0, freq_hz: 20.0, then_hz: 18.0, at_s: 1.01 };
        for (e, at) in [(&c, 2.0), (&s, 1.01)] {
            let before = e.eval(at - 1e-9).0;
            let after = e.eval(at + 1e-9).0;
            assert!((before - after).abs() < 1e-6, "{e:?}");
        }
    }

    #[test]
    fn a_timelines_points_are_its_displacements_turned_or_evaluated() {
        let changes = [crate::timeline::Change {
            name: None,
            at_s: 0.5,
            freq_hz: Some(25.0),
            amplitude_mm: Some(0.1),
            ramp_s: 0.2,
        }];
        let segments = crate::timeline::build(20.0, 0.18e-3, &changes, 1e-4).unwrap();
        let e = Excitation::Timeline { segments, names: Vec::new() };
        // Steady (turned), on the change's boundary, in the ramp (turned, chirped), across the
        // ramp's end, steady after it (turned).
        for t0 in [0.1234, 0.5, 0.6, 0.69995, 0.95] {
            let mut xs = e.samples(t0, 5e-6, 20);
            let mut points = vec![xs.first()];
            points.extend((0..20).map(|_| xs.advance()));
            for (i, x) in points.iter().enumerate() {
                let exact = e.eval(t0 + i as f64 * 5e-6).0;
                assert!((x - exact).abs() < 1e-15, "t0 {t0}, point {i}: {x} vs {exact}");
            }
            if let Some((x, v)) = xs.end() {
                let (ex, ev) = e.eval(t0 + 20.0 * 5e-6);
                assert!((x - ex).abs() < 1e-15 && (v - ev).abs() < 1e-12, "t0 {t0}: {x} {v} vs {ex} {ev}");
            }
        }
        let turned = |t0: f64| match &e {
            Excitation::Timeline { segments, .. } => {
                crate::timeline::span(segments, t0, t0 + 1e-4).map(|s| s.chirp_hz_per_s)
            }
            _ => None,
        };
        // Steady, a change between, in the ramp (25 Hz reached over 0.2 s), across its end, after it.
        let chirp = 5.0 / 0.2;
        assert_eq!([0.1234, 0.49995, 0.6, 0.69995, 0.95].map(turned), [Some(0.0), None, Some(chirp), None, Some(0.0)]);
    }
}
