//! Property tests (issue #23): every input a peer or a user gives the bridge's parsers and
//! decoders is accepted or refused with a reason, and never panics. 10^4 cases each by default;
//! `PROPTEST_CASES=1000000` for a long run (figures in `tests/MEASUREMENTS.md`).

use bridge::sample::{Command, SensorSample, from_bytes};
use bridge_runtime::cli;
use bridge_runtime::sequence::{SequenceTracker, Step};
use proptest::prelude::*;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(10_000);
    ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() }
}

/// Text a user may type for a number: digits, signs, exponents, specials and garbage.
fn number_text() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| format!("{v:e}")),
        "[-+0-9.eE:,a-z ]{0,24}",
        Just("NaN".to_string()),
        Just("-inf".to_string()),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn samples_and_commands_decode_from_any_bytes_exactly_when_the_size_is_theirs(
        bytes in proptest::collection::vec(any::<u8>(), 0..256)
    ) {
        let s = from_bytes::<SensorSample>(&bytes);
        prop_assert_eq!(s.is_some(), bytes.len() == std::mem::size_of::<SensorSample>());
        let c = from_bytes::<Command>(&bytes);
        prop_assert_eq!(c.is_some(), bytes.len() == std::mem::size_of::<Command>());
        if let Some(c) = c {
            prop_assert_eq!(bridge::sample::to_bytes(&c), &bytes[..]);
        }
    }

    #[test]
    fn a_sequence_of_any_numbers_is_tracked_without_overflow_and_gaps_stay_bounded(
        seqs in proptest::collection::vec(prop_oneof![any::<u64>(), 0..100u64, (u64::MAX - 100)..=u64::MAX], 1..64)
    ) {
        let mut t = SequenceTracker::new();
        let mut lost: u64 = 0;
        for &seq in &seqs {
            let step = t.observe(seq);
            let counted = match step {
                Step::First { skipped } | Step::Restart { skipped } => skipped,
                Step::Gap { missing } => missing,
                Step::Next | Step::Repeat | Step::Jump { .. } => 0,
            };
            prop_assert!(counted <= SequenceTracker::DEFAULT_MAX_GAP, "{step:?}");
            lost = lost.checked_add(counted).ok_or_else(|| TestCaseError::fail("overflow"))?;
            prop_assert_eq!(t.last(), Some(seq));
        }
    }

    #[test]
    fn number_flags_take_only_values_within_their_ranges(text in number_text()) {
        if let Ok(v) = cli::positive(&text) { prop_assert!(v.is_finite() && v > 0.0); }
        if let Ok(v) = cli::non_negative(&text) { prop_assert!(v.is_finite() && v >= 0.0); }
        if let Ok(v) = cli::duration_s(&text) { prop_assert!(v > 0.0 && v <= cli::MAX_RUN_S); }
        if let Ok(v) = cli::time_s(&text) { prop_assert!((0.0..=cli::MAX_RUN_S).contains(&v)); }
        if let Ok(v) = cli::excitation_hz(&text) { prop_assert!(cli::EXCITATION_HZ.contains(&v)); }
        if let Ok(v) = cli::tick_rate_hz(&text) { prop_assert!(cli::TICK_RATES_HZ.contains(&v)); }
        if let Ok(v) = cli::fraction_or_zero(&text) { prop_assert!((0.0..=1.0).contains(&v)); }
        for r in [cli::positive(&text), cli::duration_s(&text), cli::excitation_hz(&text)] {
            if let Err(why) = r { prop_assert!(!why.is_empty()); }
        }
    }

    #[test]
    fn value_lists_hold_at_most_their_bound_each_value_in_range(
        text in prop_oneof![
            "[-+0-9.eE:,]{0,40}",
            (any::<f64>(), any::<f64>(), any::<f64>()).prop_map(|(a, b, c)| format!("{a}:{b}:{c}")),
            (0.0..1e4f64, 0.0..1e4f64, 1e-6..1e3f64).prop_map(|(a, b, c)| format!("{a}:{b}:{c},7")),
        ]
    ) {
        if let Ok(v) = cli::excitation_values(&text) {
            prop_assert!(!v.0.is_empty() && v.0.len() <= cli::MAX_VALUES, "{} values", v.0.len());
            prop_assert!(v.0.iter().all(|f| cli::EXCITATION_HZ.contains(f)));
        }
        if let Ok(v) = cli::non_negative_values(&text) {
            prop_assert!(v.0.len() <= cli::MAX_VALUES && v.0.iter().all(|x| x.is_finite() && *x >= 0.0));
        }
    }

    #[test]
    fn namespaces_and_domains_are_names_or_refused(text in "\\PC{0,80}") {
        if let Ok(ns) = cli::namespace(&text) {
            prop_assert!(ns.to_string().len() <= 64);
            prop_assert!(ns.to_string().chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'));
        }
        let _ = cli::domain(&text);
    }
}
