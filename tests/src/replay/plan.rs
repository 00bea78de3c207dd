//! How the recorded run's controller met each sample, read from the recording: the answers it
//! sent (each command's `answers_seq`, numbered without gaps by the controller's `seq`) say
//! which samples it answered; the samples between two answers whose commands are consecutive
//! were met behind the newer one and skipped, or, beyond what the controller's buffer holds,
//! overwritten before it met them. Where the numbering has a hole, the recording cannot tell.

use std::collections::BTreeMap;

use bridge::sample::{Command, SensorSample};
use serde::{Deserialize, Serialize};

/// The samples a runner's sensor buffer holds (ours and the Python package's): a backlog
/// longer than this lost its oldest samples before the controller met them.
pub const CONTROLLER_BUFFER: usize = bridge::service::CONTROLLER_SENSOR_BUFFER;

/// How the recorded controller met a sample, and so how a replay delivers it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fate {
    /// Answered by this recorded command: delivered on its own, its answer compared.
    Answered(Command),
    /// Met behind a newer sample and skipped: delivered as a backlog (flagged
    /// [`bridge::sensor_flags::BACKLOG`]) just before that newer one.
    Skipped,
    /// Overwritten in the controller's buffer before it was met: not delivered.
    Lost,
    /// The recording cannot tell: delivered on its own, its answer not compared.
    Undetermined(Why),
}

/// Why the recording cannot tell how a sample was met.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Why {
    /// Commands are missing from the numbering around it (lost on the way, or not recorded):
    /// one of them may have answered it.
    CommandsMissing,
    /// It came after the last recorded answer: the run ended before an answer, or the controller
    /// skipped it at the end of the run.
    AfterLastAnswer,
    /// The numbering starts again around it: another controller process answered from there.
    ControllerRestarted,
}

/// The samples the recording cannot tell about, by why (`hil replay`'s report).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Undetermined {
    /// Commands are missing from the numbering around them.
    pub commands_missing: u64,
    /// After the last recorded answer.
    pub after_last_answer: u64,
    /// Where the controller's numbering starts again (a restarted controller).
    pub controller_restarted: u64,
    /// The first such sample's number.
    pub first_tick: Option<u64>,
}

impl Undetermined {
    /// Counts one.
    pub fn count(&mut self, why: Why, seq: u64) {
        match why {
            Why::CommandsMissing => self.commands_missing += 1,
            Why::AfterLastAnswer => self.after_last_answer += 1,
            Why::ControllerRestarted => self.controller_restarted += 1,
        }
        self.first_tick.get_or_insert(seq);
    }

    /// All of them.
    pub fn total(&self) -> u64 {
        self.commands_missing + self.after_last_answer + self.controller_restarted
    }
}

/// Each sample's fate, in the recording's order.
pub fn fates(samples: &[SensorSample], commands: &[Command]) -> Vec<Fate> {
    // The first command that answered each sample (a repeat is not a second answer).
    let mut answers: BTreeMap<u64, Command> = BTreeMap::new();
    for c in commands {
        answers.entry(c.answers_seq).or_insert(*c);
    }
    let mut out = Vec::with_capacity(samples.len());
    // The samples since the last answered one, and that answer's command number.
    let (mut pending, mut last_command): (usize, Option<u64>) = (0, None);
    for s in samples {
        let Some(c) = answers.get(&s.seq) else {
            out.push(Fate::Skipped); // for now: settled at the next answer, or at the end
            pending += 1;
            continue;
        };
        let expected = last_command.map_or(0, |n| n + 1);
        let between = match c.seq.cmp(&expected) {
            std::cmp::Ordering::Equal => None,
            std::cmp::Ordering::Greater => Some(Why::CommandsMissing),
            std::cmp::Ordering::Less => Some(Why::ControllerRestarted),
        };
        settle(&mut out, pending, between);
        (pending, last_command) = (0, Some(c.seq));
        out.push(Fate::Answered(*c));
    }
    settle(&mut out, pending, Some(Why::AfterLastAnswer));
    out
}

/// The `pending` fates at the end of `out`: skipped (the newest the buffer held, the older ones
/// lost) between two consecutive answers, else undetermined.
fn settle(out: &mut [Fate], pending: usize, why: Option<Why>) {
    let start = out.len() - pending;
    let held = pending.min(CONTROLLER_BUFFER - 1);
    for (i, f) in out[start..].iter_mut().enumerate() {
        *f = match why {
            Some(why) => Fate::Undetermined(why),
            None if i < pending - held => Fate::Lost,
            None => Fate::Skipped,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(n: u64) -> Vec<SensorSample> {
        (0..n).map(|seq| SensorSample { seq, ..SensorSample::default() }).collect()
    }

    fn answer(seq: u64, answers_seq: u64) -> Command {
        Command { seq, answers_seq, ..Command::default() }
    }

    fn kinds(f: &[Fate]) -> String {
        f.iter()
            .map(|f| match f {
                Fate::Answered(_) => 'a',
                Fate::Skipped => 's',
                Fate::Lost => 'l',
                Fate::Undetermined(Why::CommandsMissing) => 'm',
                Fate::Undetermined(Why::AfterLastAnswer) => 'e',
                Fate::Undetermined(Why::ControllerRestarted) => 'r',
            })
            .collect()
    }

    #[test]
    fn samples_between_consecutive_answers_were_skipped_and_a_hole_in_the_numbering_is_said() {
        // Answers 0, 1, 4 (commands 0, 1, 2): 2 and 3 skipped; 5 and 6 after the last.
        let c = [answer(0, 0), answer(1, 1), answer(2, 4)];
        assert_eq!(kinds(&fates(&samples(7), &c)), "aassaee");
        // Command 2 is missing: it answered 2, 3 or 4, which the recording cannot tell.
        let c = [answer(0, 0), answer(1, 1), answer(3, 5)];
        assert_eq!(kinds(&fates(&samples(6), &c)), "aammma");
        // Skipped before the first answer, as after any (the controller was there from 0).
        assert_eq!(kinds(&fates(&samples(3), &[answer(0, 2)])), "ssa");
        // A restarted controller counts from 0 again.
        assert_eq!(kinds(&fates(&samples(4), &[answer(0, 0), answer(1, 1), answer(0, 3)])), "aara");
        // A repeated command is not a second answer.
        assert_eq!(kinds(&fates(&samples(2), &[answer(0, 0), answer(0, 0), answer(1, 1)])), "aa");
    }

    #[test]
    fn a_backlog_longer_than_the_buffer_lost_its_oldest() {
        let n = CONTROLLER_BUFFER as u64 + 10;
        let f = fates(&samples(n + 1), &[answer(0, 0), answer(1, n)]);
        let lost = f.iter().filter(|f| **f == Fate::Lost).count();
        let skipped = f.iter().filter(|f| **f == Fate::Skipped).count();
        assert_eq!((lost, skipped), (10, CONTROLLER_BUFFER - 1));
        assert_eq!(&kinds(&f)[..3], "all");
    }
}
