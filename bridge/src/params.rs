//! Live tuning's contract: a parameter's spec (name, unit, range: the range its flag parses
//! with), the request and the reply that carry it over iceoryx2's request-response pattern
//! (`<ns>/parameters/<owner>`, [`crate::service::ParamServer`]), and the record of a change.

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Longest parameter name, bytes (ASCII, NUL-padded in the payloads).
pub const NAME_LEN: usize = 32;
/// Longest unit, bytes.
pub const UNIT_LEN: usize = 16;
/// Most changes a summary lists (the rest are counted).
pub const MAX_CHANGES_LISTED: usize = 1024;
/// `at_tick` of a request that applies at the next tick boundary.
pub const NEXT_TICK: u64 = u64::MAX;

/// The range of a number: one definition for a flag's parser and the live parameter it sets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// (0, 1].
    Fraction,
    /// [0, 1].
    FractionOrZero,
    /// (0, ∞), finite.
    Positive,
    /// [0, ∞), finite.
    NonNegative,
    /// [min, max]: a bound the run sets (the stroke, the command limit).
    Closed(f64, f64),
    /// [min, max): below a bound the run sets (half the tick rate).
    Below(f64, f64),
    /// (min, max): strictly within two bounds (a preload below the drive's ratings).
    Open(f64, f64),
}

impl Range {
    /// `v`, or what it must be.
    pub fn check(self, v: f64) -> Result<f64, String> {
        if self.contains(v) { Ok(v) } else { Err(format!("must be {}", self.said())) }
    }

    /// Whether `v` is within it (no allocation: the loops ask it of a peer's request).
    #[inline]
    pub fn contains(self, v: f64) -> bool {
        match self {
            Self::Fraction => v > 0.0 && v <= 1.0,
            Self::FractionOrZero => (0.0..=1.0).contains(&v),
            Self::Positive => v.is_finite() && v > 0.0,
            Self::NonNegative => v.is_finite() && v >= 0.0,
            Self::Closed(min, max) => v.is_finite() && (min..=max).contains(&v),
            Self::Below(min, max) => v.is_finite() && v >= min && v < max,
            Self::Open(min, max) => v.is_finite() && v > min && v < max,
        }
    }

    /// What a value must be, in words.
    fn said(self) -> String {
        match self {
            Self::Fraction | Self::FractionOrZero => format!("within {self}"),
            Self::Positive => "positive and finite".into(),
            Self::NonNegative => "zero or positive, and finite".into(),
            // Each end infinite: any finite number.
            _ if self.bounds() == (f64::NEG_INFINITY, f64::INFINITY) => "finite".into(),
            Self::Closed(..) | Self::Below(..) | Self::Open(..) => format!("within {self}"),
        }
    }

    /// The ranges of fixed ends.
    pub const FIXED: [Range; 4] = [Self::Fraction, Self::FractionOrZero, Self::Positive, Self::NonNegative];

    /// The range a reply gives: its text (`(0, 1]`) and its ends. None: text of another shape.
    pub fn of_reply(text: &str, min: f64, max: f64) -> Option<Self> {
        if let Some(r) = Self::FIXED.into_iter().find(|r| r.to_string() == text) {
            return Some(r);
        }
        match (text.as_bytes().first(), text.as_bytes().last()) {
            (Some(b'['), Some(b')')) => Some(Self::Below(min, max)),
            (Some(b'('), Some(b')')) => Some(Self::Open(min, max)),
            // Open at an infinite end only (no variant is open below a finite end).
            (Some(b'('), Some(b']')) => (min == f64::NEG_INFINITY).then_some(Self::Closed(min, max)),
            // A text cut at its field's length has lost its closing bracket: the ends say, and
            // an upper end of unknown kind is taken as the text's lower one (`(`: open).
            (Some(b'['), _) => Some(Self::Closed(min, max)),
            (Some(b'('), _) => Some(Self::Open(min, max)),
            _ => None,
        }
    }

    /// Its ends (open or closed: see its text).
    pub fn bounds(self) -> (f64, f64) {
        match self {
            Self::Fraction | Self::FractionOrZero => (0.0, 1.0),
            Self::Positive | Self::NonNegative => (0.0, f64::INFINITY),
            Self::Closed(min, max) | Self::Below(min, max) | Self::Open(min, max) => (min, max),
        }
    }

    /// Its text as a NUL-padded field (cut at `N` bytes), written without allocating.
    pub fn field<const N: usize>(self) -> [u8; N] {
        use std::io::Write as _;
        let mut out = [0; N];
        // A text longer than the field is cut there (the reply's ends are exact).
        let _ = write!(&mut out[..], "{self}");
        out
    }
}

/// The range as interval text: `(0, 1]`, `[-18, 18]`; an infinite end is open, as no value
/// there is taken (`(-inf, inf)`: finite).
impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let below = |min: &f64| if min.is_infinite() { '(' } else { '[' };
        let above = |max: &f64| if max.is_infinite() { ')' } else { ']' };
        match self {
            Self::Fraction => f.write_str("(0, 1]"),
            Self::FractionOrZero => f.write_str("[0, 1]"),
            Self::Positive => f.write_str("(0, inf)"),
            Self::NonNegative => f.write_str("[0, inf)"),
            Self::Closed(min, max) => write!(f, "{}{min}, {max}{}", below(min), above(max)),
            Self::Below(min, max) => write!(f, "{}{min}, {max})", below(min)),
            Self::Open(min, max) => write!(f, "({min}, {max})"),
        }
    }
}

/// A parameter an owner (a control law, the plant) lets a user change during a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Its name, as `hil tune set NAME=VALUE` gives it (the flag's, without `--`).
    pub name: &'static str,
    /// Its unit (`1` for a number without one).
    pub unit: &'static str,
    /// Its range.
    pub range: Range,
}

/// What a [`ParamRequest`] asks.
pub mod param_ops {
    /// Every parameter, a reply each.
    pub const LIST: u32 = 0;
    /// One parameter's value.
    pub const GET: u32 = 1;
    /// A new value, from a tick on.
    pub const SET: u32 = 2;
}

/// A [`ParamReply`]'s status.
pub mod param_status {
    /// A parameter listed or read, or an owner with none (`count` 0).
    pub const OK: u32 = 0;
    /// Set: its new value applies from `tick` on.
    pub const APPLIED: u32 = 1;
    /// No parameter of that name here.
    pub const UNKNOWN: u32 = 2;
    /// The value is outside the range (`range`); nothing changed.
    pub const OUT_OF_RANGE: u32 = 3;
    /// Refused for another reason (the tick asked has passed, too many changes waiting).
    pub const REFUSED: u32 = 4;
}

/// A request to a parameter's owner.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("resonant_eha::ParamRequest::v1")]
pub struct ParamRequest {
    /// [`param_ops`].
    pub op: u32,
    /// Explicit padding, always zero.
    pub reserved: u32,
    /// The parameter (GET, SET), ASCII, NUL-padded.
    pub name: [u8; NAME_LEN],
    /// SET: the new value, in the parameter's unit.
    pub value: f64,
    /// SET: the tick it applies from ([`NEXT_TICK`]: the next boundary; lock-step runs name one,
    /// so that a tuned run repeats).
    pub at_tick: u64,
}

impl ParamRequest {
    /// The iceoryx2 type name, for clients in other languages.
    pub const TYPE_NAME: &'static str = "resonant_eha::ParamRequest::v1";

    /// A read of `name`.
    pub fn get(name: &str) -> Self {
        Self { op: param_ops::GET, name: field(name), ..Self::default() }
    }

    /// A change of `name` to `value` from `at_tick` on (None: the next tick).
    pub fn set(name: &str, value: f64, at_tick: Option<u64>) -> Self {
        Self { op: param_ops::SET, name: field(name), value, at_tick: at_tick.unwrap_or(NEXT_TICK), reserved: 0 }
    }
}

impl Default for ParamRequest {
    fn default() -> Self {
        Self { op: param_ops::LIST, reserved: 0, name: [0; NAME_LEN], value: 0.0, at_tick: NEXT_TICK }
    }
}

/// One reply (a LIST gets `count` of them, `index` 0 to `count - 1`).
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("resonant_eha::ParamReply::v1")]
pub struct ParamReply {
    /// [`param_status`].
    pub status: u32,
    /// This reply's place among the request's replies.
    pub index: u32,
    /// How many replies the request gets.
    pub count: u32,
    /// Zero in a reply. In an announcement on `<ns>/parameter_changes`: its owner, 1 + its
    /// place in [`crate::service::PARAM_OWNERS`] (1 the controller, 2 the plant).
    pub reserved: u32,
    /// The parameter, ASCII, NUL-padded.
    pub name: [u8; NAME_LEN],
    /// Its unit.
    pub unit: [u8; UNIT_LEN],
    /// Its range as text (`(0, 1]`).
    pub range: [u8; UNIT_LEN],
    /// Its value (after a SET: the new one; NaN: the owner did not say).
    pub value: f64,
    /// After a SET: the value before (NaN: the owner did not say).
    pub previous: f64,
    /// Its range's ends.
    pub min: f64,
    /// Its range's upper end.
    pub max: f64,
    /// After a SET: the first tick the new value applies to.
    pub tick: u64,
}

/// `s` as a NUL-padded field (cut at `N` bytes).
pub fn field<const N: usize>(s: &str) -> [u8; N] {
    let mut out = [0; N];
    let n = s.len().min(N);
    out[..n].copy_from_slice(&s.as_bytes()[..n]);
    out
}

/// A NUL-padded field as text (None: not ASCII).
pub fn text(f: &[u8]) -> Option<&str> {
    let end = f.iter().position(|&b| b == 0).unwrap_or(f.len());
    let s = std::str::from_utf8(&f[..end]).ok()?;
    s.is_ascii().then_some(s)
}

impl ParamReply {
    /// The iceoryx2 type name, for clients in other languages.
    pub const TYPE_NAME: &'static str = "resonant_eha::ParamReply::v1";

    /// A reply about `spec` whose value is `value`.
    pub fn about(spec: &ParamSpec, value: f64) -> Self {
        let (min, max) = spec.range.bounds();
        Self {
            name: field(spec.name),
            unit: field(spec.unit),
            range: spec.range.field(),
            value,
            min,
            max,
            count: 1,
            ..Self::default()
        }
    }

    /// Its value, if the owner said it (a law may leave [`ParamSpec`]s' values unsaid: NaN).
    pub fn value_said(&self) -> Option<f64> {
        self.value.is_finite().then_some(self.value)
    }

    /// After a SET: the value before, if the owner said it.
    pub fn previous_said(&self) -> Option<f64> {
        self.previous.is_finite().then_some(self.previous)
    }

    /// An announcement's owner (`controller`, `plant`), if it names one.
    pub fn owner(&self) -> Option<&'static str> {
        let place = usize::try_from(self.reserved).ok()?.checked_sub(1)?;
        crate::service::PARAM_OWNERS.get(place).copied()
    }

    /// `(was V)` of a SET's answer, `(was not said)` where the owner did not say it.
    pub fn was(&self) -> String {
        self.previous_said().map_or_else(|| "(was not said)".into(), |v| format!("(was {v})"))
    }
}

/// A change an owner applied (`parameter_changes` of its summary).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ParameterChange {
    /// The parameter.
    pub name: String,
    /// Its new value.
    pub value: f64,
    /// Its value before (null: the owner's law did not say it).
    pub previous: Option<f64>,
    /// The first tick (sample `seq`) the new value applied to.
    pub tick: u64,
    /// The tick the request named, if it named one.
    pub at_tick: Option<u64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    #[test]
    fn the_payloads_have_the_layout_the_readme_gives() {
        assert_eq!(size_of::<ParamRequest>(), 56);
        assert_eq!((offset_of!(ParamRequest, name), offset_of!(ParamRequest, value)), (8, 40));
        assert_eq!(offset_of!(ParamRequest, at_tick), 48);
        assert_eq!(size_of::<ParamReply>(), 120);
        assert_eq!((offset_of!(ParamReply, name), offset_of!(ParamReply, unit)), (16, 48));
        assert_eq!((offset_of!(ParamReply, range), offset_of!(ParamReply, value)), (64, 80));
        assert_eq!(offset_of!(ParamReply, tick), 112);
        // SAFETY: type_name only returns the static name given in #[type_name].
        assert_eq!(unsafe { ParamRequest::type_name() }, ParamRequest::TYPE_NAME);
        // SAFETY: as above.
        assert_eq!(unsafe { ParamReply::type_name() }, ParamReply::TYPE_NAME);
    }

    fn params_text(f: &[u8]) -> &str {
        text(f).unwrap_or("")
    }

    #[test]
    fn a_range_checks_as_its_flag_does_and_names_itself() {
        assert_eq!(Range::Fraction.check(1.0), Ok(1.0));
        assert_eq!(Range::Fraction.check(0.0), Err("must be within (0, 1]".into()));
        assert!(Range::FractionOrZero.check(f64::NAN).is_err() && Range::Positive.check(f64::INFINITY).is_err());
        assert_eq!(text(&field::<8>("gain")), Some("gain"));
        assert_eq!(text(&field::<4>("identification")), Some("iden"));
        assert_eq!(text(&[0xff, 0]), None);
        for r in Range::FIXED.into_iter().chain([
            Range::Closed(-18.0, 18.0),
            Range::Below(0.001, 5000.0),
            Range::Open(-2.1, 2.1),
        ]) {
            let (min, max) = r.bounds();
            assert_eq!(Range::of_reply(params_text(&r.field::<UNIT_LEN>()), min, max), Some(r));
        }
        assert_eq!(Range::Closed(-18.0, 18.0).check(18.5), Err("must be within [-18, 18]".into()));
        assert_eq!(Range::Below(0.001, 5000.0).check(5000.0), Err("must be within [0.001, 5000)".into()));
        assert_eq!(Range::Below(0.001, 5000.0).check(4999.0), Ok(4999.0));
        assert_eq!(Range::Open(-2.1, 2.1).check(-2.1), Err("must be within (-2.1, 2.1)".into()));
        // An infinite end is open in the text, and the range it reads back takes the same values.
        let finite = Range::Closed(f64::NEG_INFINITY, f64::INFINITY);
        assert_eq!(
            (finite.to_string(), finite.check(f64::INFINITY)),
            ("(-inf, inf)".into(), Err("must be finite".into()))
        );
        for r in [finite, Range::Closed(f64::NEG_INFINITY, 18.0), Range::Closed(0.0, f64::INFINITY)] {
            let (min, max) = r.bounds();
            let back = Range::of_reply(&r.to_string(), min, max).unwrap();
            for v in [f64::NEG_INFINITY, -1e300, 0.0, 18.0, 18.5, f64::INFINITY, f64::NAN] {
                assert_eq!(back.check(v).is_ok(), r.check(v).is_ok(), "{r} read back as {back}, at {v}");
            }
        }
        assert_eq!(Range::of_reply("(0, 1]", 0.0, 1.0), Some(Range::Fraction));
        assert_eq!(Range::of_reply("(0.5, 1]", 0.5, 1.0), None);
        // Cut at the field's end: the ends still say.
        assert_eq!(Range::of_reply("[0.00123456, 1.2", 0.00123456, 1.23456), Some(Range::Closed(0.00123456, 1.23456)));
        let preload = Range::Open(-1.0625, 1.0625);
        let cut = params_text(&preload.field::<UNIT_LEN>()).to_string();
        assert_eq!((cut.as_str(), Range::of_reply(&cut, -1.0625, 1.0625)), ("(-1.0625, 1.0625", Some(preload)));
    }
}
