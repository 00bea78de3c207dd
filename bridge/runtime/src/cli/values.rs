//! List flags (`--freqs`, `hil margin`'s sweeps): comma-separated values, each a number or an
//! inclusive range `START:STOP:STEP`, so that a sweep is written as it is meant
//! (`--freqs 5:30:2.5` is 5, 7.5, ..., 30).

use super::{fraction_or_zero, non_negative, number, positive};

/// The most values one list flag takes.
pub const MAX_VALUES: usize = 1000;

/// The values of a list flag, in the order given.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Values(pub Vec<f64>);

impl std::ops::Deref for Values {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.0
    }
}

impl Values {
    /// Parses `s`: items separated by commas, each a number or `START:STOP:STEP` (STOP − START a
    /// whole number of STEPs, STEP positive), each value checked by `each`; at most
    /// [`MAX_VALUES`] values.
    pub fn parse(s: &str, each: impl Fn(&str) -> Result<f64, String>) -> Result<Self, String> {
        let mut out = Vec::new();
        for item in s.split(',').map(str::trim) {
            if item.is_empty() {
                return Err(format!("`{s}`: an empty item (values are separated by single commas)"));
            }
            let texts = match item.split(':').collect::<Vec<_>>().as_slice() {
                [one] => vec![one.to_string()],
                [start, stop, step] => range(start, stop, step, MAX_VALUES - out.len())?,
                _ => return Err(format!("`{item}`: a value is a number or a range START:STOP:STEP")),
            };
            for t in texts {
                out.push(each(&t).map_err(|e| format!("{t}: {e}"))?);
            }
            if out.len() > MAX_VALUES {
                return Err(format!("more than {MAX_VALUES} values"));
            }
        }
        Ok(Self(out))
    }
}

/// The values of `START:STOP:STEP` as text, in the decimals the user wrote (so `0:1:0.1` gives
/// `0.3`, not `0.30000000000000004`); at most `room` of them.
fn range(start: &str, stop: &str, step: &str, room: usize) -> Result<Vec<String>, String> {
    let (a, b, h) = (number(start)?, number(stop)?, number(step)?);
    if !(a.is_finite() && b.is_finite() && h.is_finite() && h > 0.0 && b >= a) {
        return Err(format!("`{start}:{stop}:{step}`: a range needs finite START <= STOP and a positive STEP"));
    }
    let steps = (b - a) / h;
    if (steps - steps.round()).abs() > 1e-9 * steps.max(1.0) {
        return Err(format!("`{start}:{stop}:{step}`: STOP - START is not a whole number of STEPs"));
    }
    if steps.round() >= room as f64 {
        return Err(format!("`{start}:{stop}:{step}`: more than {MAX_VALUES} values"));
    }
    let decimals = [start, step].iter().map(|t| decimals(t)).max().unwrap_or(0).min(15);
    Ok((0..=steps.round() as usize).map(|i| format!("{:.*}", decimals, a + i as f64 * h)).collect())
}

/// The digits after the decimal point of a number as written (`2.5e-3` counts its exponent).
fn decimals(text: &str) -> usize {
    let t = text.trim().to_ascii_lowercase();
    let (mantissa, exponent) = t.split_once('e').unwrap_or((&t, "0"));
    let after = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i64;
    (after - exponent.parse::<i64>().unwrap_or(0)).clamp(0, 15) as usize
}

/// A list of positive, finite numbers.
pub fn positive_values(s: &str) -> Result<Values, String> {
    Values::parse(s, positive)
}

/// A list of excitation frequencies, each within [`super::EXCITATION_HZ`].
pub fn excitation_values(s: &str) -> Result<Values, String> {
    Values::parse(s, super::excitation_hz)
}

/// A list of numbers, each zero or positive and finite.
pub fn non_negative_values(s: &str) -> Result<Values, String> {
    Values::parse(s, non_negative)
}

/// A list of numbers within [0, 1].
pub fn fraction_or_zero_values(s: &str) -> Result<Values, String> {
    Values::parse(s, fraction_or_zero)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_expand_inclusively_in_the_decimals_written() {
        let v = |s: &str| positive_values(s).map(|v| v.0);
        assert_eq!(v("5:30:2.5").unwrap(), [5.0, 7.5, 10.0, 12.5, 15.0, 17.5, 20.0, 22.5, 25.0, 27.5, 30.0]);
        assert_eq!(v("20").unwrap(), [20.0]);
        assert_eq!(v("5, 10:20:5,7.5").unwrap(), [5.0, 10.0, 15.0, 20.0, 7.5]);
        assert_eq!(non_negative_values("0:1:0.1").unwrap()[3], 0.3);
        assert_eq!(non_negative_values("0:16:1").unwrap().len(), 17);
        assert_eq!(non_negative_values("1e-3:3e-3:1e-3").unwrap().0, [1e-3, 2e-3, 3e-3]);
    }

    #[test]
    fn what_is_not_a_list_or_a_range_is_refused_with_a_reason() {
        for (bad, why) in [
            ("5,7.5,...,30", "not a number"),
            ("5:30", "START:STOP:STEP"),
            ("30:5:2.5", "START <= STOP"),
            ("5:30:0", "positive STEP"),
            ("5:30:7", "whole number"),
            ("0:1e9:1", "more than"),
            ("5,,10", "empty item"),
            ("0:10:5", "must be positive"),
            ("nan:1:1", "finite"),
        ] {
            let e = positive_values(bad).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
        assert!(fraction_or_zero_values("0:1.5:0.5").unwrap_err().contains("[0, 1]"));
        let many = vec!["1"; MAX_VALUES + 1].join(",");
        assert!(positive_values(&many).unwrap_err().contains("more than"));
    }
}
