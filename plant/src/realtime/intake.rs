//! The plant's command intake: it takes every command that has arrived, stamps it, puts it in
//! its bucket (on time, late, rejected; losses from the gaps in the numbering) and keeps the one
//! that answers the awaited sample for the next tick.

use bridge::clock;
use bridge::pacing::{Pacer, WaitMode};
use bridge::sample::{Command, command_flags, sensor_flags};
use bridge::{BridgeError, PlantEnd};
use bridge_runtime::sequence::Step;

use super::accounts::{Accounts, Latencies, RING};
use super::recorder::{Event, Tap};

/// The schedule: t_k = t0 + k·period.
#[derive(Clone, Copy)]
pub(super) struct Schedule {
    pub t0: u64,
    pub period: u64,
}

impl Schedule {
    /// A wake-up more than this many periods after a tick was due is a stall of the process.
    pub const STALL_PERIODS: u64 = 10;

    #[inline]
    pub fn tick(&self, k: u64) -> u64 {
        self.t0 + k * self.period
    }

    /// If `now` is more than [`Self::STALL_PERIODS`] periods past tick k's time, moves the
    /// schedule on so that tick k is the next period boundary after `now` (a stall is not
    /// replayed) and returns the tick slots skipped.
    #[inline]
    pub fn skip_stall(&mut self, k: u64, now: u64) -> Option<u64> {
        let late = now.checked_sub(self.tick(k))?;
        if late <= Self::STALL_PERIODS * self.period {
            return None;
        }
        let skipped = late / self.period + 1;
        self.t0 += skipped * self.period;
        Some(skipped)
    }
}

/// The command flags a controller may set; a command with any other bit is refused.
const KNOWN_COMMAND_FLAGS: u32 = command_flags::INPUT_REJECTED | command_flags::OUTPUT_LIMITED;

/// A controller's answer to a handshake sample: flagged HANDSHAKE and nothing else, number 0 and
/// no torque (its stamps are free). Any other command with the HANDSHAKE bit is a command, and
/// refused.
#[inline]
fn is_handshake_answer(c: &Command) -> bool {
    c.flags == command_flags::HANDSHAKE && c.seq == 0 && c.torque_demand_nm == 0.0 && c.reserved == 0
}

/// Where a received command went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Bucket {
    /// A spare answer to a handshake sample: not a command, not counted.
    HandshakeAnswer,
    /// The number of the command before it again: never applied twice.
    Duplicate,
    /// Refused: a torque not finite or over the limit, an answer to a sample not sent, an
    /// unknown flag or a non-zero `reserved`.
    Rejected,
    /// The on-time answer to the awaited sample: it is `pending`, for the next tick.
    OnTime,
    /// Valid, but not the on-time answer to the awaited sample.
    Late,
}

/// The intake's books: the accounts, the schedule and the command awaited. Pure: no I/O, so
/// that every command a peer can send is tested against them (`intake_properties`).
pub(super) struct Books {
    pub accounts: Accounts,
    pub schedule: Schedule,
    pub limit_nm: f64,
    /// The on-time answer to the awaited sample, once it has come.
    pub pending: Option<Command>,
    /// The awaited sample was answered with a command that was refused (lock-step goes on,
    /// holding the last command, instead of waiting for an answer that will not come).
    pub refused: bool,
    /// The on-time answer's latencies, recorded once the sample it feeds is out
    /// ([`Books::record_latencies`]): off the answer's path to the next sample.
    pub unrecorded: Option<Latencies>,
}

/// The loop's transport side: the bridge end, the pacer, the books, and the recording's tap.
pub(super) struct CommandIntake<'a> {
    pub end: &'a PlantEnd,
    pub pacer: Pacer,
    pub books: Books,
    pub tap: Option<Tap>,
}

impl CommandIntake<'_> {
    /// Takes every waiting command. `awaited` is the sample whose answer is due at `deadline`;
    /// `sent` how many samples exist. With `until_answered`, stops at the command that answers
    /// `awaited` (or is refused for it): lock-step's step goes on without a receive that finds
    /// nothing, and any command behind it is taken at the next poll.
    #[inline]
    pub fn poll(
        &mut self,
        awaited: Option<u64>,
        deadline: u64,
        sent: u64,
        until_answered: bool,
    ) -> Result<(), BridgeError> {
        while let Some(c) = self.end.receive_command()? {
            let now = clock::now_ns();
            let bucket = self.books.sort(c, now, (awaited, deadline), sent);
            // A spare handshake answer is not a command: neither counted nor recorded.
            if let Some(tap) = self.tap.as_mut().filter(|_| bucket != Bucket::HandshakeAnswer) {
                tap.command(&c, now);
                let refused = match bucket {
                    Bucket::Rejected => Some(Event::CommandRejected(c.seq)),
                    Bucket::Duplicate => Some(Event::CommandDuplicate(c.seq)),
                    Bucket::Late => Some(Event::CommandLate(c.seq)),
                    Bucket::HandshakeAnswer | Bucket::OnTime => None,
                };
                if let Some(e) = refused {
                    tap.event(e, sent);
                }
            }
            if until_answered && (bucket == Bucket::OnTime || self.books.refused) {
                break;
            }
        }
        Ok(())
    }

    /// Waits in the pacer's mode until `deadline`, polling for the answer to `awaited`; with
    /// `until_answer`, returns as soon as that answer is there. Returns the time it returned.
    #[inline]
    pub fn wait(
        &mut self,
        awaited: Option<u64>,
        deadline: u64,
        sent: u64,
        until_answer: bool,
    ) -> Result<u64, BridgeError> {
        loop {
            let now = clock::now_ns();
            self.poll(awaited, deadline, sent, false)?;
            let answered = self.books.answered(awaited);
            if now >= deadline || (until_answer && answered) || bridge::signal::termination_requested() {
                return Ok(now);
            }
            match self.pacer.mode {
                WaitMode::Spin => std::hint::spin_loop(),
                WaitMode::Hybrid | WaitMode::Block if answered => self.pacer.idle_towards(deadline, now),
                WaitMode::Hybrid => std::hint::spin_loop(),
                WaitMode::Block => self.end.wait_for_command(std::time::Duration::from_nanos(deadline - now))?,
            }
        }
    }

    /// Lock-step's spinning wait: polls until the answer to `awaited` is there (or refused) or
    /// `give_up` has passed. The clock is read only every [`CLOCK_EVERY`] polls: the give-up time
    /// is far, and nothing else here needs it. Other wait modes wait as [`Self::wait`] does.
    /// Returns the last time read.
    #[inline]
    pub fn wait_lockstep(&mut self, awaited: Option<u64>, give_up: u64, sent: u64) -> Result<u64, BridgeError> {
        if self.pacer.mode != WaitMode::Spin {
            return self.wait(awaited, give_up, sent, true);
        }
        let (mut now, mut polls) = (clock::now_ns(), 0u32);
        loop {
            self.poll(awaited, give_up, sent, true)?;
            let answered = self.books.answered(awaited);
            if answered || now >= give_up || bridge::signal::termination_requested() {
                return Ok(now);
            }
            polls = polls.wrapping_add(1);
            if polls.is_multiple_of(CLOCK_EVERY) {
                now = clock::now_ns();
            }
            std::hint::spin_loop();
        }
    }
}

/// Lock-step's polls between two reads of the clock.
const CLOCK_EVERY: u32 = 64;

impl Books {
    /// Whether the sample `awaited` (if any) has had its answer: on time, or refused.
    #[inline]
    pub fn answered(&self, awaited: Option<u64>) -> bool {
        awaited.is_none() || self.pending.is_some() || self.refused
    }

    /// Puts a command received at `now` in its bucket. `awaited` is the sample whose answer is
    /// due at its deadline; `sent` how many samples exist.
    #[inline]
    pub fn sort(&mut self, c: Command, now: u64, (awaited, deadline): (Option<u64>, u64), sent: u64) -> Bucket {
        if is_handshake_answer(&c) {
            return Bucket::HandshakeAnswer;
        }
        if self.count(&c, sent) == Step::Repeat {
            self.accounts.duplicates += 1;
            self.accounts.carry_flags |= sensor_flags::COMMAND_REJECTED;
            return Bucket::Duplicate;
        }
        let valid = c.torque_demand_nm.is_finite()
            && c.torque_demand_nm.abs() <= self.limit_nm
            && c.answers_seq < sent
            && c.flags & !KNOWN_COMMAND_FLAGS == 0
            && c.reserved == 0;
        if !valid {
            self.accounts.rejected += 1;
            self.accounts.carry_flags |= sensor_flags::COMMAND_REJECTED;
            self.refused |= Some(c.answers_seq) == awaited;
            return Bucket::Rejected;
        }
        self.take(c, now, awaited, deadline, sent)
    }

    /// Counts a received command and the gaps in the numbering before it; returns the step.
    #[inline]
    fn count(&mut self, c: &Command, sent: u64) -> Step {
        let a = &mut self.accounts;
        a.commands_received += 1;
        let step = a.commands.observe(c.seq);
        match step {
            Step::First { skipped } => a.lost += skipped,
            Step::Gap { missing } => a.lost += missing,
            // A restarted controller counting from 0 again, or an old command replayed.
            Step::Restart { .. } => a.command_restarts += 1,
            // In order, or a repeat (the caller's).
            Step::Next | Step::Repeat | Step::Jump { .. } => {}
        }
        if c.answers_seq < sent {
            a.highest_answer = a.highest_answer.max(Some(c.answers_seq));
        }
        step
    }

    /// A valid command arrived at `now`: its latencies, and on time or late.
    #[inline]
    fn take(&mut self, c: Command, now: u64, awaited: Option<u64>, deadline: u64, sent: u64) -> Bucket {
        let a = &mut self.accounts;
        let j = c.answers_seq;
        let recent = sent - j <= RING as u64;
        let tick_time = if recent { a.tick_times[(j as usize) % RING] } else { self.schedule.tick(j) };
        // The legs need the controller's stamps on this machine's clock: a client that does
        // not stamp (zeros), or stamps on another clock, leaves them out.
        let sent_at = a.send_times[(j as usize) % RING];
        let stamped =
            recent && sent_at <= c.receive_time_ns && c.receive_time_ns <= c.send_time_ns && c.send_time_ns <= now;
        a.legs_left_out += u64::from(recent && !stamped);
        let legs =
            stamped.then(|| [c.receive_time_ns - sent_at, c.send_time_ns - c.receive_time_ns, now - c.send_time_ns]);
        let latencies = Latencies { round_trip: now.saturating_sub(tick_time), legs };
        if Some(j) == awaited && now <= deadline && self.pending.is_none() {
            a.last_on_time_round_trip_ns = latencies.round_trip;
            if let Some(earlier) = self.unrecorded.replace(latencies) {
                a.histograms.record(earlier);
            }
            self.pending = Some(c);
            Bucket::OnTime
        } else {
            a.histograms.record(latencies);
            a.late += 1;
            a.carry_flags |= sensor_flags::COMMAND_LATE;
            Bucket::Late
        }
    }

    /// Records the on-time answer's latencies, if they wait.
    #[inline]
    pub fn record_latencies(&mut self) {
        if let Some(l) = self.unrecorded.take() {
            self.accounts.histograms.record(l);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Schedule;

    #[test]
    fn a_stall_moves_the_schedule_on_instead_of_replaying_it() {
        let mut s = Schedule { t0: 1_000_000, period: 100_000 }; // 10 kHz
        // Ten periods late is lateness, not a stall: the tick stays where it was.
        assert_eq!(s.skip_stall(5, s.tick(5) + 10 * 100_000), None);
        assert_eq!(s.skip_stall(5, s.tick(5) - 1), None); // early
        assert_eq!(s.tick(5), 1_500_000);
        // Woken 2.05 ms after tick 5 was due: tick 5 becomes the next boundary after now.
        let now = s.tick(5) + 2_050_000;
        assert_eq!(s.skip_stall(5, now), Some(21));
        assert!(s.tick(5) > now && s.tick(5) <= now + 100_000, "{}", s.tick(5));
        assert_eq!(s.tick(6) - s.tick(5), 100_000); // the period is kept
    }
}
