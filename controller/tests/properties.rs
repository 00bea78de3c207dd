//! Property tests (issue #23): the controller answers any sample a peer may send (any bits in
//! every field) with a finite torque, flagging what it refused; it never panics. 10^4 cases by
//! default; `PROPTEST_CASES=1000000` for a long run.

use bridge::SensorSample;
use bridge::sample::from_bytes;
use controller::{AdaptiveConfig, Controller, Mode};
use proptest::prelude::*;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(10_000);
    ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() }
}

/// A sample of any bits (a peer's), or a plausible one with one field set to anything.
fn sample() -> impl Strategy<Value = SensorSample> {
    let size = std::mem::size_of::<SensorSample>();
    prop_oneof![
        proptest::collection::vec(any::<u8>(), size).prop_map(|b| from_bytes(&b).unwrap_or_default()),
        (any::<f64>(), any::<u64>(), any::<u32>()).prop_map(|(v, seq, flags)| {
            let mut s = SensorSample { seq, flags, sim_time_s: seq as f64 * 1e-4, ..SensorSample::default() };
            s.channels.load_cell_force_n = v;
            s
        }),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn every_answer_is_finite_whatever_the_samples(samples in proptest::collection::vec(sample(), 1..32)) {
        for mode in [Mode::Adaptive(AdaptiveConfig::default()), Mode::Passive { torque_nm: 1.0 }] {
            let mut c = Controller::new(mode);
            for s in &samples {
                let command = c.step(s);
                prop_assert!(command.torque_demand_nm.is_finite(), "{command:?} for {s:?}");
                prop_assert_eq!(command.answers_seq, s.seq);
            }
        }
    }
}
