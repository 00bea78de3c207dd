//! A scenario's expectations (`[[expect]]`): a named check over a window of simulated time, its
//! bound in the check's own unit (the key says it: `at_least_db`, `at_most_s`, `at_most_nm`).
//! A check or a key the bench does not know, a bound out of its range or a window outside the
//! run is refused where the file is read.

use serde::{Deserialize, Serialize};

/// The name of the check that every sample and command is accounted for (a yes or no).
pub const ACCOUNTED: &str = "accounted";

/// What a check measures, and its bound. The bound's key carries the unit; a key of another
/// unit is an unknown key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "check", rename_all = "snake_case", deny_unknown_fields)]
pub enum Check {
    /// The paper's RMS reduction over the window: k·X/√2 over the net force's RMS (×).
    ForceRmsReduction {
        /// At least this reduction, ×.
        at_least: f64,
    },
    /// The reduction of the net force's fundamental over the window: 20·log10(k·X / |F₁|), dB.
    FundamentalReductionDb {
        /// At least this, dB.
        at_least_db: f64,
    },
    /// How long after the window's start the fundamental's reduction, averaged over `periods`
    /// periods, stays at or above `threshold_db` to the window's end (as `hil margin` measures
    /// convergence), s.
    ConvergeS {
        /// The reduction that counts as converged, dB.
        threshold_db: f64,
        /// Periods averaged (1 to 100).
        #[serde(default = "default_periods")]
        periods: usize,
        /// Converged within this, s.
        at_most_s: f64,
    },
    /// The largest |applied torque|, N·m.
    TorquePeakNm {
        /// At most this, N·m.
        at_most_nm: f64,
    },
    /// The RMS of the applied torque (its mean included), N·m.
    TorqueRmsNm {
        /// At most this, N·m.
        at_most_nm: f64,
    },
    /// Ticks in the safe state.
    SafeStateTicks {
        /// At most this many.
        at_most: u64,
    },
    /// The fraction of the window's ticks in the safe state (an outage's window: held).
    SafeStateFraction {
        /// At least this, 0 to 1.
        at_least: f64,
    },
    /// The fraction of ticks whose answer missed its deadline.
    DeadlineMissRate {
        /// At most this, 0 to 1.
        at_most: f64,
    },
    /// A percentile of the plant's round trip over the whole run, µs (real time only).
    RoundTripUs {
        /// Which: p50, p90, p99, p999, p9999 or max.
        percentile: Percentile,
        /// At most this, µs.
        at_most_us: f64,
    },
    /// Every sample and every command accounted for, across both processes (the whole run).
    Accounted {},
    /// Ticks outside the model's envelope.
    EnvelopeTicks {
        /// At most this many.
        at_most: u64,
    },
    /// Commands the plant refused.
    RejectedCommands {
        /// At most this many.
        at_most: u64,
    },
}

fn default_periods() -> usize {
    3
}

/// A percentile of a latency histogram, as the summaries name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
#[allow(missing_docs)]
pub enum Percentile {
    P50,
    P90,
    P99,
    P999,
    P9999,
    Max,
}

/// Whether a check's bound is a floor or a ceiling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Relation {
    /// Passes when measured ≥ bound.
    AtLeast,
    /// Passes when measured ≤ bound.
    AtMost,
}

impl Check {
    /// The check's name as the file spells it.
    pub fn kind(&self) -> &'static str {
        match self {
            Check::ForceRmsReduction { .. } => "force_rms_reduction",
            Check::FundamentalReductionDb { .. } => "fundamental_reduction_db",
            Check::ConvergeS { .. } => "converge_s",
            Check::TorquePeakNm { .. } => "torque_peak_nm",
            Check::TorqueRmsNm { .. } => "torque_rms_nm",
            Check::SafeStateTicks { .. } => "safe_state_ticks",
            Check::SafeStateFraction { .. } => "safe_state_fraction",
            Check::DeadlineMissRate { .. } => "deadline_miss_rate",
            Check::RoundTripUs { .. } => "round_trip_us",
            Check::Accounted {} => ACCOUNTED,
            Check::EnvelopeTicks { .. } => "envelope_ticks",
            Check::RejectedCommands { .. } => "rejected_commands",
        }
    }

    /// The bound, its relation and its unit (`""` for a count or a fraction, `x` for a ratio).
    pub fn bound(&self) -> (f64, Relation, &'static str) {
        use Relation::{AtLeast, AtMost};
        match self {
            Check::ForceRmsReduction { at_least } => (*at_least, AtLeast, "x"),
            Check::FundamentalReductionDb { at_least_db } => (*at_least_db, AtLeast, "dB"),
            Check::ConvergeS { at_most_s, .. } => (*at_most_s, AtMost, "s"),
            Check::TorquePeakNm { at_most_nm } | Check::TorqueRmsNm { at_most_nm } => (*at_most_nm, AtMost, "N·m"),
            Check::SafeStateFraction { at_least } => (*at_least, AtLeast, ""),
            Check::DeadlineMissRate { at_most } => (*at_most, AtMost, ""),
            Check::RoundTripUs { at_most_us, .. } => (*at_most_us, AtMost, "µs"),
            Check::Accounted {} => (1.0, AtLeast, ""),
            Check::SafeStateTicks { at_most }
            | Check::EnvelopeTicks { at_most }
            | Check::RejectedCommands { at_most } => (*at_most as f64, AtMost, ""),
        }
    }

    /// Whether it measures the whole run only (it takes no window).
    pub fn whole_run_only(&self) -> bool {
        matches!(self, Check::RoundTripUs { .. } | Check::Accounted {})
    }

    /// Its numbers in range: the bound's key and rule when not.
    pub fn validate(&self) -> Result<(), String> {
        let range = |key: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!("`{key}` must be between {lo} and {hi}, got {v}"))
            }
        };
        match self {
            Check::ForceRmsReduction { at_least } => range("at_least", *at_least, 0.0, 1e9),
            Check::FundamentalReductionDb { at_least_db } => range("at_least_db", *at_least_db, -200.0, 200.0),
            Check::ConvergeS { threshold_db, periods, at_most_s } => {
                range("threshold_db", *threshold_db, -200.0, 200.0)?;
                range("periods", *periods as f64, 1.0, 100.0)?;
                range("at_most_s", *at_most_s, 0.0, 1e6)
            }
            Check::TorquePeakNm { at_most_nm } | Check::TorqueRmsNm { at_most_nm } => {
                range("at_most_nm", *at_most_nm, 0.0, 1e6)
            }
            Check::SafeStateFraction { at_least } => range("at_least", *at_least, 0.0, 1.0),
            Check::DeadlineMissRate { at_most } => range("at_most", *at_most, 0.0, 1.0),
            Check::RoundTripUs { at_most_us, .. } => range("at_most_us", *at_most_us, 0.0, 1e9),
            Check::Accounted {}
            | Check::SafeStateTicks { .. }
            | Check::EnvelopeTicks { .. }
            | Check::RejectedCommands { .. } => Ok(()),
        }
    }
}

/// Where a check looks, as the file gives it: from `from_s` to `to_s`, or from the change named
/// `after` for `within_s` (or to the run's end). None of them: the whole run after settling.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WindowSpec {
    /// Start, s of simulated time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_s: Option<f64>,
    /// End, s of simulated time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_s: Option<f64>,
    /// The name of the timeline change the window starts at (the tick it took effect at).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub after: Option<String>,
    /// With `after`: the window's length, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub within_s: Option<f64>,
}

impl WindowSpec {
    /// The keys a window takes, beside a check's own.
    pub const KEYS: [&'static str; 4] = ["from_s", "to_s", "after", "within_s"];

    /// Whether any key was given.
    pub fn given(&self) -> bool {
        self != &Self::default()
    }
}

/// One expectation: a named check over a window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Expect {
    /// Its name (the JUnit testcase's).
    pub name: String,
    /// Where it looks.
    #[serde(flatten)]
    pub window: WindowSpec,
    /// What it checks.
    #[serde(flatten)]
    pub check: Check,
}

impl Expect {
    /// An `[[expect]]` table: its name, its window keys, and the check's own keys (only those).
    /// `Err`: the key at fault and why, for the caller to place.
    pub fn from_table(mut table: toml::Table) -> Result<Self, String> {
        let name = match table.remove("name") {
            Some(toml::Value::String(s)) if (1..=200).contains(&s.len()) => s,
            Some(_) => return Err("`name` must be a string of 1 to 200 characters".into()),
            None => return Err("missing `name`".into()),
        };
        let mut window = toml::Table::new();
        for key in WindowSpec::KEYS {
            if let Some(v) = table.remove(key) {
                window.insert(key.into(), v);
            }
        }
        let window: WindowSpec = deserialize(window).map_err(|e| format!("`{name}`: {e}"))?;
        // A check's keys reach serde through its tag, which forgets their names: a negative
        // value is refused here, by its key, where only a reduction in dB may be negative.
        for (key, v) in &table {
            let negative = v.as_integer().is_some_and(|i| i < 0) || v.as_float().is_some_and(|f| f < 0.0);
            if negative && !key.ends_with("_db") {
                return Err(format!("`{name}`: `{key}` must not be negative"));
            }
        }
        let check: Check = deserialize(table).map_err(|e| format!("`{name}`: {e}"))?;
        check.validate().map_err(|e| format!("`{name}`: {e}"))?;
        Ok(Self { name, window, check })
    }
}

/// A table into `T`, the error naming the key.
fn deserialize<T: serde::de::DeserializeOwned>(table: toml::Table) -> Result<T, String> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let at = e.path().to_string();
        // toml's message may go on a line naming the key again: the first line, the key once.
        let inner = e.inner().to_string();
        let message = inner.lines().next().unwrap_or_default().trim();
        if at == "." { message.to_string() } else { format!("`{at}`: {message}") }
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn parse(text: &str) -> Result<Expect, String> {
        Expect::from_table(toml::from_str(text).unwrap())
    }

    #[test]
    fn an_expectation_reads_its_window_and_its_checks_own_keys() {
        let e =
            parse("name = \"settles\"\ncheck = \"converge_s\"\nafter = \"step1\"\nthreshold_db = 20\nat_most_s = 2")
                .unwrap();
        assert_eq!(e.window, WindowSpec { after: Some("step1".into()), ..WindowSpec::default() });
        assert_eq!(e.check, Check::ConvergeS { threshold_db: 20.0, periods: 3, at_most_s: 2.0 });
        assert_eq!(e.check.bound(), (2.0, Relation::AtMost, "s"));
        assert_eq!(parse("name = \"a\"\ncheck = \"accounted\"").unwrap().check, Check::Accounted {});
    }

    #[test]
    fn an_unknown_check_a_bound_of_another_unit_or_a_negative_bound_is_refused_naming_the_key() {
        for (text, said) in [
            ("name = \"a\"\ncheck = \"pressure_peak_bar\"\nat_most = 1", "unknown variant `pressure_peak_bar`"),
            ("name = \"a\"\ncheck = \"converge_s\"\nthreshold_db = 20\nat_most_ms = 2", "unknown field `at_most_ms`"),
            ("name = \"a\"\ncheck = \"torque_peak_nm\"\nat_most_nm = -1", "`at_most_nm` must not be negative"),
            ("name = \"a\"\ncheck = \"deadline_miss_rate\"\nat_most = 2", "`at_most` must be between 0 and 1"),
            ("name = \"a\"\ncheck = \"safe_state_ticks\"\nat_most = -1", "`a`: `at_most` must not be negative"),
            ("name = \"a\"\ncheck = \"accounted\"\nfrom = 1", "unknown field `from`"),
            ("check = \"accounted\"", "missing `name`"),
            ("name = \"a\"\nat_most = 1", "missing field `check`"),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.contains(said), "{text}: {e}");
        }
    }
}
