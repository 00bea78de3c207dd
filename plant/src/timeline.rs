//! The excitation's timeline (issue #21): the frequency and the amplitude of the test machine's
//! sine, set at once or ramped, on simulated time. Each change starts at a tick boundary (the
//! first at or after the time the file names), so that a lock-step run applies it at the same
//! tick every time; the phase is continuous across every change.

use std::f64::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::config_file::{self, ConfigError};

/// Most changes a timeline holds (a tick's substeps search them).
pub const MAX_CHANGES: usize = 256;

/// A timeline file (`plant run --timeline F`): its changes in the order they happen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimelineFile {
    /// The changes (`[[change]]` tables).
    #[serde(default)]
    pub change: Vec<Change>,
}

impl TimelineFile {
    /// Reads a timeline file (at most [`config_file::MAX_CONFIG_BYTES`], [`MAX_CHANGES`] changes).
    pub fn load(path: &std::path::Path) -> Result<Self, TimelineError> {
        let text = config_file::read(path)?;
        let file: Self = config_file::parse(&text, &path.display().to_string())?;
        if file.change.len() > MAX_CHANGES {
            return Err(TimelineError::TooMany(file.change.len()));
        }
        Ok(file)
    }
}

/// One change, as a timeline file gives it: from `at_s`, the frequency and the amplitude go to
/// the values given (the others stay), at once (`ramp_s = 0`) or linearly over `ramp_s` (a
/// frequency ramp is a linear chirp).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Change {
    /// A name the expectations refer to (`after = "step1"`).
    #[serde(default)]
    pub name: Option<String>,
    /// When it starts, s (the first tick boundary at or after it).
    pub at_s: f64,
    /// The frequency it goes to, Hz.
    #[serde(default)]
    pub freq_hz: Option<f64>,
    /// The amplitude it goes to, mm.
    #[serde(default)]
    pub amplitude_mm: Option<f64>,
    /// Over how long, s (0: at once).
    #[serde(default)]
    pub ramp_s: f64,
}

/// A stretch of the built timeline: from `start_s` (a tick boundary, tick `start_tick`) the
/// frequency and the amplitude go linearly from their `from` to their `to` values over `ramp_s`,
/// then hold until the next segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// The tick it starts at.
    pub start_tick: u64,
    /// Its start, s: `start_tick` periods.
    pub start_s: f64,
    /// Frequency at its start and after its ramp, Hz.
    pub freq_hz: [f64; 2],
    /// Amplitude at its start and after its ramp, m.
    pub amplitude_m: [f64; 2],
    /// Ramp time, s (0: at once).
    pub ramp_s: f64,
    /// Phase at its start, rad (the last segment's phase there: continuous).
    pub phase_rad: f64,
    /// The tick period it was built on, s.
    pub period_s: f64,
}

/// Why a timeline cannot be used: the change (its place in the file, from 1) and the rule.
#[derive(Debug, thiserror::Error)]
pub enum TimelineError {
    /// A value out of its range.
    #[error("timeline change {index}: `{field}` must be {rule}, got {value}")]
    Range {
        /// The change, from 1.
        index: usize,
        /// Its key.
        field: &'static str,
        /// The range.
        rule: &'static str,
        /// What it was.
        value: f64,
    },
    /// Changes out of order, or one starting inside the last one's ramp.
    #[error("timeline change {index}: starts at {at_s} s, before the change before it ends ({end_s} s)")]
    Overlap {
        /// The change, from 1.
        index: usize,
        /// Its start, s.
        at_s: f64,
        /// Where the one before ends, s.
        end_s: f64,
    },
    /// More changes than [`MAX_CHANGES`].
    #[error("a timeline holds at most {MAX_CHANGES} changes, got {0}")]
    TooMany(usize),
    /// The file could not be read or parsed.
    #[error(transparent)]
    File(#[from] ConfigError),
}

fn check(index: usize, field: &'static str, value: f64, positive: bool) -> Result<f64, TimelineError> {
    let ok = value.is_finite() && if positive { value > 0.0 } else { value >= 0.0 };
    let rule = if positive { "positive and finite" } else { "zero or positive and finite" };
    if ok { Ok(value) } else { Err(TimelineError::Range { index, field, rule, value }) }
}

impl Segment {
    /// The segment's end of ramp, s.
    fn ramp_end_s(&self) -> f64 {
        self.start_s + self.ramp_s
    }

    /// Phase (rad), frequency (Hz), amplitude (m) and its rate (m/s) at `t` within it.
    #[inline]
    fn state(&self, t: f64) -> (f64, f64, f64, f64) {
        let tau = (t - self.start_s).max(0.0);
        let ([f0, f1], [a0, a1]) = (self.freq_hz, self.amplitude_m);
        if tau < self.ramp_s {
            let r = tau / self.ramp_s;
            let phase = self.phase_rad + TAU * (f0 * tau + 0.5 * (f1 - f0) * tau * r);
            (phase, f0 + (f1 - f0) * r, a0 + (a1 - a0) * r, (a1 - a0) / self.ramp_s)
        } else {
            let ramped = TAU * 0.5 * (f0 + f1) * self.ramp_s;
            (self.phase_rad + ramped + TAU * f1 * (tau - self.ramp_s), f1, a1, 0.0)
        }
    }
}

/// Builds the segments of a sine of `freq_hz` and `amplitude_m` that changes as `changes` say,
/// on ticks of `period_s`.
pub fn build(freq_hz: f64, amplitude_m: f64, changes: &[Change], period_s: f64) -> Result<Vec<Segment>, TimelineError> {
    if changes.len() > MAX_CHANGES {
        return Err(TimelineError::TooMany(changes.len()));
    }
    let first = Segment {
        start_tick: 0,
        start_s: 0.0,
        freq_hz: [check(0, "freq_hz", freq_hz, true)?; 2],
        amplitude_m: [check(0, "amplitude_mm", amplitude_m, false)?; 2],
        ramp_s: 0.0,
        phase_rad: 0.0,
        period_s,
    };
    let mut segments = Vec::with_capacity(changes.len() + 1);
    segments.push(first);
    for (i, c) in changes.iter().enumerate() {
        let index = i + 1;
        let last = segments[segments.len() - 1];
        let at_s = check(index, "at_s", c.at_s, false)?;
        let ramp_s = check(index, "ramp_s", c.ramp_s, false)?;
        // The first boundary at or after at_s (a time a rounding error off a boundary is on it).
        let ticks = at_s / period_s;
        let start_tick = if (ticks - ticks.round()).abs() <= 1e-6 { ticks.round() } else { ticks.ceil() } as u64;
        let start_s = start_tick as f64 * period_s;
        if start_s < last.ramp_end_s() || (start_tick <= last.start_tick && index > 1) {
            return Err(TimelineError::Overlap { index, at_s, end_s: last.ramp_end_s() });
        }
        let to_freq = c.freq_hz.map(|f| check(index, "freq_hz", f, true)).transpose()?.unwrap_or(last.freq_hz[1]);
        let to_amp = c.amplitude_mm.map(|a| check(index, "amplitude_mm", a, false)).transpose()?.map(|a| a * 1e-3);
        let (phase_rad, _, _, _) = last.state(start_s);
        segments.push(Segment {
            start_tick,
            start_s,
            freq_hz: [last.freq_hz[1], to_freq],
            amplitude_m: [last.amplitude_m[1], to_amp.unwrap_or(last.amplitude_m[1])],
            ramp_s,
            phase_rad: phase_rad % TAU,
            period_s,
        });
    }
    Ok(segments)
}

/// A live change from tick `tick` (`hil tune`): the frequency and the amplitude go at once to
/// those given (the others stay), phase-continuous. The timeline's later changes go on from it
/// to their own targets, as built. The segments wholly past are dropped (time only moves on),
/// and the vector is never grown (the loop allocates nothing): false when it has no room.
pub fn cut_in(segments: &mut Vec<Segment>, tick: u64, freq_hz: Option<f64>, amplitude_m: Option<f64>) -> bool {
    let Some(first) = segments.first().copied() else { return false };
    let mut i = segments.partition_point(|s| s.start_tick <= tick);
    if i > 1 {
        segments.drain(..i - 1);
        i = 1;
    }
    if segments.len() == segments.capacity() || i == 0 {
        return false;
    }
    let start_s = tick as f64 * first.period_s;
    let (phase, f, a, _) = segments[i - 1].state(start_s);
    let (to_f, to_a) = (freq_hz.unwrap_or(f), amplitude_m.unwrap_or(a));
    let live = Segment {
        start_tick: tick,
        start_s,
        freq_hz: [to_f; 2],
        amplitude_m: [to_a; 2],
        ramp_s: 0.0,
        phase_rad: phase % TAU,
        period_s: first.period_s,
    };
    segments.insert(i, live);
    for j in i + 1..segments.len() {
        let (phase, f, a, _) = segments[j - 1].state(segments[j].start_s);
        let s = &mut segments[j];
        (s.freq_hz[0], s.amplitude_m[0], s.phase_rad) = (f, a, phase % TAU);
    }
    true
}

/// The segment `t` is in. A segment holds from just after its start: the boundary itself (the
/// end of tick `start_tick - 1`, so that tick's sample) is the last segment's, and a time within
/// a thousandth of a tick of it counts as on it (the simulated time is a sum of ticks, a
/// rounding error off the boundary). So the change shows first in sample `start_tick`.
#[inline]
fn at(segments: &[Segment], t: f64) -> &Segment {
    &segments[index_at(segments, t)]
}

/// The place of the segment `t` is in ([`at`]).
#[inline]
fn index_at(segments: &[Segment], t: f64) -> usize {
    let i = segments.partition_point(|s| s.start_s + 1e-3 * s.period_s < t);
    i.saturating_sub(1).min(segments.len() - 1)
}

/// A stretch of one segment a phasor can be turned over ([`span`]): the state at its start and
/// how it changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    /// Phase at the start, rad.
    pub phase_rad: f64,
    /// Frequency at the start, Hz.
    pub freq_hz: f64,
    /// The frequency's rate, Hz/s (a ramp's chirp; 0 steady).
    pub chirp_hz_per_s: f64,
    /// Amplitude at the start, m.
    pub amplitude_m: f64,
    /// The amplitude's rate, m/s.
    pub amplitude_rate_m_per_s: f64,
}

/// The state at `t0` and its rates, when `t0` to `t1` lies within one segment: before the next
/// one's start and on one side of its ramp's end (in the ramp the phase is a quadratic, after
/// it a line). None where a change or a ramp's end falls between.
#[inline]
pub fn span(segments: &[Segment], t0: f64, t1: f64) -> Option<Span> {
    let i = index_at(segments, t0);
    let s = &segments[i];
    let next_starts = segments.get(i + 1).is_some_and(|n| n.start_s + 1e-3 * n.period_s < t1);
    let in_ramp = t0 - s.start_s < s.ramp_s;
    if next_starts || (in_ramp && t1 - s.start_s > s.ramp_s) {
        return None;
    }
    let (phase_rad, freq_hz, amplitude_m, amplitude_rate_m_per_s) = s.state(t0);
    let chirp_hz_per_s = if in_ramp { (s.freq_hz[1] - s.freq_hz[0]) / s.ramp_s } else { 0.0 };
    Some(Span { phase_rad, freq_hz, chirp_hz_per_s, amplitude_m, amplitude_rate_m_per_s })
}

/// Displacement x (m) and velocity ẋ (m/s) at `t`.
#[inline]
pub fn eval(segments: &[Segment], t: f64) -> (f64, f64) {
    let (phase, freq, amp, amp_rate) = at(segments, t).state(t);
    let (s, c) = phase.sin_cos();
    (amp * s, amp_rate * s + amp * TAU * freq * c)
}

/// The frequency at `t`, Hz.
pub fn frequency_hz(segments: &[Segment], t: f64) -> f64 {
    at(segments, t).state(t).1
}

/// The amplitude at `t`, m.
pub fn amplitude_m(segments: &[Segment], t: f64) -> f64 {
    at(segments, t).state(t).2
}

#[cfg(test)]
mod tests {
    use super::*;

    fn change(at_s: f64, freq_hz: Option<f64>, amplitude_mm: Option<f64>, ramp_s: f64) -> Change {
        Change { name: None, at_s, freq_hz, amplitude_mm, ramp_s }
    }

    #[test]
    fn each_change_starts_at_the_first_tick_boundary_at_or_after_its_time() {
        let period = 1e-4; // 10 kHz
        let changes = [change(1.0, Some(18.0), None, 0.0), change(1.00005, None, Some(0.1), 0.0)];
        let s = build(20.0, 0.18e-3, &changes, period).unwrap();
        assert_eq!((s[1].start_tick, s[1].freq_hz), (10_000, [20.0, 18.0]));
        assert_eq!((s[2].start_tick, s[2].amplitude_m), (10_001, [0.18e-3, 0.1e-3]));
        // Two changes on one tick: the second would start inside the first.
        let same = [changes[0].clone(), change(1.0, None, Some(0.1), 0.0)];
        let err = build(20.0, 0.18e-3, &same, period).unwrap_err();
        assert!(matches!(err, TimelineError::Overlap { index: 2, .. }), "{err}");
    }

    #[test]
    fn the_phase_is_continuous_and_the_velocity_its_derivative_across_changes() {
        // Times off whole cycles, so that a phase restarted at 0 would show.
        let changes = [
            change(0.5137, Some(18.0), None, 0.0),
            change(1.0371, Some(25.0), Some(0.3), 1.9),
            change(3.6203, Some(15.0), None, 0.0),
        ];
        let s = build(20.0, 0.18e-3, &changes, 1e-4).unwrap();
        for at in [s[1].start_s, s[2].start_s, s[2].start_s + 1.9, s[3].start_s] {
            // Either side of the boundary, beyond the thousandth of a tick that counts as on it.
            let (before, after) = (eval(&s, at - 1e-6).0, eval(&s, at + 1e-6).0);
            assert!((before - after).abs() < 1e-7, "at {at}: {before} vs {after}");
        }
        for t in [0.2, 0.7, 1.3, 2.9, 3.2, 4.0] {
            let h = 1e-7;
            let numeric = (eval(&s, t + h).0 - eval(&s, t - h).0) / (2.0 * h);
            let v = eval(&s, t).1;
            assert!((numeric - v).abs() <= 1e-6 * v.abs().max(1e-3), "at {t}: {numeric} vs {v}");
        }
        let mid = s[2].start_s + 0.95;
        assert!((frequency_hz(&s, mid) - 21.5).abs() < 1e-12 && frequency_hz(&s, 3.2) == 25.0);
    }

    #[test]
    fn a_live_change_cuts_in_phase_continuous_and_later_changes_go_on_from_it() {
        let mut s = build(20.0, 0.18e-3, &[change(2.0, None, Some(0.1), 1.0)], 1e-4).unwrap();
        s.reserve_exact(1);
        assert!(cut_in(&mut s, 5_137, Some(25.0), None));
        let at = s[1].start_s;
        assert_eq!((s[1].start_tick, s[1].freq_hz, s[1].amplitude_m), (5_137, [25.0; 2], [0.18e-3; 2]));
        let (before, after) = (eval(&s, at - 1e-6).0, eval(&s, at + 1e-6).0);
        assert!((before - after).abs() < 1e-7, "{before} vs {after}");
        // The file's ramp goes on from the live frequency to its own amplitude.
        assert_eq!((s[2].freq_hz[0], s[2].amplitude_m), (25.0, [0.18e-3, 0.1e-3]));
        let (before, after) = (eval(&s, 2.0 - 1e-6).0, eval(&s, 2.0 + 1e-6).0);
        assert!((before - after).abs() < 1e-7, "{before} vs {after}");
        // The segments wholly past go: a burst of changes keeps the one in effect and the new.
        for tick in 30_000..40_000 {
            assert!(cut_in(&mut s, tick, None, Some(0.05e-3)));
        }
        assert_eq!((s.len(), frequency_hz(&s, 4.0), amplitude_m(&s, 4.0)), (2, 20.0, 0.05e-3));
        // No room, and nothing past to drop: refused, nothing changed.
        let built = build(20.0, 0.18e-3, &[change(2.0, None, Some(0.1), 1.0)], 1e-4).unwrap();
        let mut full = Vec::with_capacity(built.len());
        full.extend_from_slice(&built);
        assert_eq!(full.capacity(), full.len());
        assert!(!cut_in(&mut full, 10, Some(21.0), None));
        assert_eq!(full, built);
    }

    #[test]
    fn bad_timelines_are_refused_with_the_change_and_the_key() {
        let bad = [
            (vec![change(-1.0, None, None, 0.0)], "change 1: `at_s`"),
            (vec![change(1.0, Some(0.0), None, 0.0)], "change 1: `freq_hz`"),
            (vec![change(1.0, None, Some(f64::NAN), 0.0)], "change 1: `amplitude_mm`"),
            (vec![change(1.0, None, None, 2.0), change(2.0, Some(5.0), None, 0.0)], "change 2: starts at 2"),
            (vec![change(2.0, None, None, 0.0), change(1.0, None, None, 0.0)], "change 2: starts at 1"),
        ];
        for (changes, what) in bad {
            let e = build(20.0, 1e-4, &changes, 1e-3).unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
        }
        let many = vec![change(1.0, None, None, 0.0); MAX_CHANGES + 1];
        assert!(matches!(build(20.0, 1e-4, &many, 1e-3), Err(TimelineError::TooMany(_))));
    }
}
