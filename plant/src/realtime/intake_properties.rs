//! Property tests of the plant's command intake (issue #23): any command a peer can send, at any
//! time of a run, lands in exactly one bucket without a panic, and only a valid one is taken.
//! 10^4 sequences of commands by default; `PROPTEST_CASES=1000000` for a long run.

use bridge::sample::{Command, command_flags};
use proptest::prelude::*;

use super::accounts::{Accounts, RING};
use super::intake::{Books, Bucket, Schedule};

const LIMIT_NM: f64 = 6.0;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(10_000);
    // XorShift: each case draws many values, and the default ChaCha generator, unoptimised in a
    // debug build, would be most of the time.
    let rng_algorithm = proptest::test_runner::RngAlgorithm::XorShift;
    ProptestConfig { cases, failure_persistence: None, rng_algorithm, ..ProptestConfig::default() }
}

/// A torque demand: in range, at its edges, beyond them, not finite, or any bit pattern.
fn torque() -> impl Strategy<Value = f64> {
    prop_oneof![
        -LIMIT_NM..=LIMIT_NM,
        Just(0.0),
        Just(LIMIT_NM),
        Just(-LIMIT_NM),
        Just(f64::from_bits(LIMIT_NM.to_bits() + 1)),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        any::<u64>().prop_map(f64::from_bits),
    ]
}

/// A command a controller (or a relay's peer) may send: its bytes at random, or its fields near
/// the values the intake tells apart, with which sample it answers and which number it has as
/// choices (0 to 3) the run resolves ([`answer`], [`number`]), or any number.
fn command() -> impl Strategy<Value = (Command, u64, u64)> {
    let known = [0, command_flags::INPUT_REJECTED, command_flags::OUTPUT_LIMITED, command_flags::HANDSHAKE, 1 << 7];
    let fields = (
        (0u64..=3, any::<u64>(), prop::bool::ANY),
        (0u64..=3, any::<u64>(), prop::bool::ANY),
        torque(),
        (prop::sample::select(known.to_vec()), any::<u32>(), prop::bool::weighted(0.9)),
        prop_oneof![Just(0u32), any::<u32>()],
        (any::<u64>(), any::<u64>()),
    );
    let structured = fields.prop_map(|(answers, seq, torque, (flags, raw, plain), reserved, stamps)| {
        let pick = |(choice, any, near): (u64, u64, bool)| if near { choice } else { any.max(4) };
        let c = Command {
            answers_seq: 0,
            seq: 0,
            torque_demand_nm: torque,
            receive_time_ns: stamps.0,
            send_time_ns: stamps.1,
            flags: if plain { flags } else { raw },
            reserved,
        };
        (c, pick(answers), pick(seq))
    });
    let raw = prop::array::uniform32(any::<u8>())
        .prop_flat_map(|a| (Just(a), prop::array::uniform16(any::<u8>())))
        .prop_map(|(a, b)| {
            let bytes: Vec<u8> = a.iter().chain(b.iter()).copied().collect();
            let c = bridge::sample::from_bytes::<Command>(&bytes).unwrap_or_default();
            (c, u64::MAX, u64::MAX) // as they are: nothing resolved
        });
    prop_oneof![3 => structured, 1 => raw]
}

/// One step of a run: the command, how many samples were sent meanwhile, the time it arrives
/// after the last (ns), its deadline after its arrival (ns, negative: past), and whether a
/// tick took the pending answer before it.
type Step = ((Command, u64, u64), u64, u64, i64, bool);

fn step() -> impl Strategy<Value = Step> {
    (command(), 0u64..=3, 0u64..=2_000_000, -1_000_000i64..=1_000_000, prop::bool::ANY)
}

/// The sample a command answers, by choice: the newest (awaited), the one before, one not sent
/// yet, one older than the ring of recent sample times, or (4 and over) that number.
fn answer(choice: u64, sent: u64) -> u64 {
    match choice {
        0 => sent.saturating_sub(1),
        1 => sent.saturating_sub(2),
        2 => sent,
        3 => sent.saturating_sub(RING as u64 + 1),
        n => n,
    }
}

/// A command's number, by choice: the last one again, the next, after a gap, or (4 and over)
/// that number.
fn number(choice: u64, last: u64) -> u64 {
    match choice {
        0 => last,
        1..=3 => last.saturating_add(choice * choice),
        n => n,
    }
}

thread_local! {
    /// One set of accounts a test thread reuses: made fresh, their histograms would be most of
    /// a case's time. What a run starts from is reset; the counters are checked as changes.
    static ACCOUNTS: std::cell::RefCell<Option<Accounts>> = const { std::cell::RefCell::new(None) };
}

fn books(t0: u64, period: u64) -> Books {
    let mut accounts = ACCOUNTS.with(|a| a.borrow_mut().take()).unwrap_or_else(Accounts::new);
    accounts.commands = bridge_runtime::sequence::SequenceTracker::default();
    (accounts.highest_answer, accounts.carry_flags) = (None, 0);
    let schedule = Schedule { t0, period };
    Books { accounts, schedule, limit_nm: LIMIT_NM, pending: None, refused: false, unrecorded: None }
}

/// The counters one bucket moves.
fn counters(a: &Accounts) -> [u64; 4] {
    [a.commands_received, a.duplicates, a.rejected, a.late]
}

fn valid(c: &Command, sent: u64) -> bool {
    let known = command_flags::INPUT_REJECTED | command_flags::OUTPUT_LIMITED;
    c.torque_demand_nm.is_finite()
        && c.torque_demand_nm.abs() <= LIMIT_NM
        && c.answers_seq < sent
        && c.flags & !known == 0
        && c.reserved == 0
}

/// Runs the steps against fresh books; checks each bucket and the books' identity at the end.
fn run(t0: u64, period: u64, start: u64, steps: &[Step]) -> Result<(), TestCaseError> {
    let mut b = books(t0, period);
    let at_start = counters(&b.accounts);
    let (mut sent, mut now, mut last_seq, mut taken) = (0, t0, 0u64, 0u64);
    for &((mut c, answers, seq), more, after, until, tick) in steps {
        // The samples sent meanwhile, with their times as the loop keeps them.
        let newer = if sent == 0 { start + more } else { sent + more };
        for j in newer.saturating_sub(RING as u64).max(sent)..newer {
            b.accounts.tick_times[(j as usize) % RING] = b.schedule.tick(j);
        }
        sent = newer;
        now = now.saturating_add(after);
        if tick && b.pending.take().is_some() {
            taken += 1;
        }
        if answers != u64::MAX {
            (c.answers_seq, c.seq) = (answer(answers, sent), number(seq, last_seq));
        }
        let awaited = sent.checked_sub(1);
        let deadline = now.saturating_add_signed(until);
        let (before, had_pending) = (counters(&b.accounts), b.pending.is_some());
        let bucket = b.sort(c, now, (awaited, deadline), sent);
        let moved: Vec<u64> = counters(&b.accounts).iter().zip(before).map(|(a, b)| a - b).collect();
        let expected = match bucket {
            Bucket::HandshakeAnswer => [0, 0, 0, 0],
            Bucket::Duplicate => [1, 1, 0, 0],
            Bucket::Rejected => [1, 0, 1, 0],
            Bucket::OnTime => [1, 0, 0, 0],
            Bucket::Late => [1, 0, 0, 1],
        };
        prop_assert_eq!(&moved[..], &expected[..], "{:?} for {:?}", bucket, c);
        match bucket {
            Bucket::OnTime => {
                prop_assert!(valid(&c, sent) && !had_pending && Some(c.answers_seq) == awaited && now <= deadline);
                prop_assert_eq!(b.pending.map(|p| p.seq), Some(c.seq));
            }
            Bucket::Late => prop_assert!(valid(&c, sent), "{:?} taken", c),
            Bucket::Rejected => {
                prop_assert!(!valid(&c, sent), "{:?} refused", c);
                prop_assert!(Some(c.answers_seq) != awaited || b.refused);
            }
            Bucket::Duplicate | Bucket::HandshakeAnswer => {}
        }
        if bucket != Bucket::HandshakeAnswer {
            last_seq = c.seq;
        }
    }
    taken += u64::from(b.pending.is_some());
    let [received, duplicates, rejected, late] = counters(&b.accounts);
    let (r0, d0, j0, l0) = (at_start[0], at_start[1], at_start[2], at_start[3]);
    prop_assert_eq!(received - r0, (duplicates - d0) + (rejected - j0) + (late - l0) + taken);
    ACCOUNTS.with(|a| *a.borrow_mut() = Some(b.accounts));
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn every_command_lands_in_one_bucket_and_only_a_valid_one_is_taken(
        t0 in 0u64..=1 << 50,
        period in 10_000u64..=1_000_000,
        start in prop_oneof![0u64..=8, 0u64..=1 << 30],
        steps in prop::collection::vec(step(), 1..64),
    ) {
        run(t0, period, start, &steps)?;
    }
}
