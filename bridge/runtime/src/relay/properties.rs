//! Property tests of a relay's inbound side (issue #23): any bytes a peer relay puts on the
//! link are decoded, refused or counted malformed without a panic, and every message is in
//! exactly one bucket. 10^4 cases by default; `PROPTEST_CASES=1000000` for a long run.

use proptest::prelude::*;

use super::local::Carried;
use super::{InboundState, Shared};
use bridge::sample::{Command, SensorSample};

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(10_000);
    // XorShift: the default ChaCha generator, unoptimised in a debug build, would be most of
    // the time.
    let rng_algorithm = proptest::test_runner::RngAlgorithm::XorShift;
    ProptestConfig { cases, failure_persistence: None, rng_algorithm, ..ProptestConfig::default() }
}

/// A message's bytes: of any length, or of the type's own size with any bits, or a message of
/// the type with any number and flags (a handshake, an end-of-run marker, bits it does not
/// define).
fn message<T: Carried>(with: fn(u64, u32) -> T) -> impl Strategy<Value = Vec<u8>> {
    let size = std::mem::size_of::<T>();
    let flags = prop_oneof![Just(0u32), 0..=T::KNOWN_FLAGS, any::<u32>()];
    let seq = prop_oneof![0u64..=16, Just(u64::MAX), Just(u64::MAX - 1), any::<u64>()];
    prop_oneof![
        prop::collection::vec(any::<u8>(), 0..=2 * size),
        prop::collection::vec(any::<u8>(), size..=size),
        (seq, flags).prop_map(move |(s, f)| bytemuck::bytes_of(&with(s, f)).to_vec()),
    ]
}

/// Delivers each message (no stand-in: nobody is served) and checks the books after each.
fn deliver_all<T: Carried>(messages: &[Vec<u8>]) -> Result<(), TestCaseError> {
    let shared = Shared { stop: Default::default(), ended: Default::default(), failure: Default::default() };
    let mut state = InboundState::<T>::new();
    for (i, bytes) in messages.iter().enumerate() {
        state.deliver(bytes, 0, &shared);
        let d = &state.direction;
        prop_assert_eq!(d.received, i as u64 + 1);
        prop_assert!(d.balanced(), "{:?}", d);
        prop_assert_eq!(d.forwarded, 0);
        prop_assert!(d.handshakes <= d.received - d.malformed - d.refused);
    }
    let d = &state.direction;
    let wrong_size = messages.iter().filter(|m| m.len() != std::mem::size_of::<T>()).count() as u64;
    prop_assert_eq!(d.malformed, wrong_size);
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn any_commands_from_the_link_are_each_in_one_bucket(
        messages in prop::collection::vec(message::<Command>(|seq, flags| Command { seq, flags, ..Command::default() }), 1..48),
    ) {
        deliver_all::<Command>(&messages)?;
    }

    #[test]
    fn any_samples_from_the_link_are_each_in_one_bucket(
        messages in prop::collection::vec(
            message::<SensorSample>(|seq, flags| SensorSample { seq, flags, ..SensorSample::default() }),
            1..48,
        ),
    ) {
        deliver_all::<SensorSample>(&messages)?;
    }
}
