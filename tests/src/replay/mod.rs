//! `hil replay`: a recording played back. *Open loop*: the recorded samples fed, in order and in
//! lock-step, to the controller under test through the real services, its commands compared
//! with the recorded ones (the regression check of a controller change). *Resimulation*: a
//! lock-step recording re-run from its recorded spec, and the new streams compared with the
//! recorded ones, hashed.

mod plan;

use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use bridge::PlantEnd;
use bridge::pacing::WaitMode;
use bridge::sample::{Command, SensorSample, command_flags, sensor_flags};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::recording::Recording;
use crate::session::Launch;
use plan::Fate;
pub use plan::Undetermined;

/// What an open-loop replay found.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct OpenLoopReport {
    /// Samples fed to the controller (each on its own, or as a backlog before a newer one).
    pub samples: u64,
    /// Samples whose recorded and replayed answers were compared.
    pub compared: u64,
    /// Samples the recording has no answer to (skipped, lost or undetermined below).
    pub unanswered_in_recording: u64,
    /// Samples the recorded controller met behind a newer one and skipped: delivered as a
    /// backlog before that one (flagged `BACKLOG`), so that the controller skips them again.
    #[serde(default)]
    pub skipped_as_recorded: u64,
    /// Samples overwritten in the recorded controller's buffer before it met them (a backlog
    /// longer than the buffer): not delivered.
    #[serde(default)]
    pub lost_as_recorded: u64,
    /// Samples the recording cannot tell how the controller met: delivered on their own, their
    /// answers not compared.
    #[serde(default)]
    pub undetermined: Undetermined,
    /// The replayed controller's `samples_skipped` (its summary), when it wrote one.
    #[serde(default)]
    pub replayed_samples_skipped: Option<u64>,
    /// Samples the replayed controller skipped otherwise than the recorded one: an answer to a
    /// sample recorded as skipped (a divergence).
    #[serde(default)]
    pub skips_differing: u64,
    /// The first of them.
    #[serde(default)]
    pub first_skip_divergent_tick: Option<u64>,
    /// The tolerance, N·m (0: the torques bit for bit).
    pub tolerance_nm: f64,
    /// Answers outside it (or with other flags).
    pub outside: u64,
    /// Their share of those compared.
    pub share_outside: f64,
    /// The first sample whose answers differ, if one does.
    pub first_divergent_tick: Option<u64>,
    /// The largest |torque difference|, N·m, and at which sample.
    pub max_abs_diff_nm: f64,
    /// Where it was.
    pub max_at_tick: Option<u64>,
}

impl OpenLoopReport {
    /// Whether the controller answered as recorded: every answer compared within the tolerance,
    /// every recorded skip skipped again, and its own count of skips the recorded one.
    pub fn passed(&self) -> bool {
        let skips_counted = self.replayed_samples_skipped.is_none_or(|n| n == self.skipped_as_recorded);
        self.outside == 0 && self.skips_differing == 0 && skips_counted
    }

    /// Compares a replayed answer with the recorded one.
    fn compare(&mut self, seq: u64, answer: &Command, old: &Command) {
        self.compared += 1;
        let diff = (answer.torque_demand_nm - old.torque_demand_nm).abs();
        let same = if self.tolerance_nm == 0.0 {
            answer.torque_demand_nm.to_bits() == old.torque_demand_nm.to_bits()
        } else {
            diff <= self.tolerance_nm
        };
        if !same || answer.flags != old.flags {
            self.outside += 1;
            self.first_divergent_tick.get_or_insert(seq);
        }
        if diff > self.max_abs_diff_nm {
            (self.max_abs_diff_nm, self.max_at_tick) = (diff, Some(seq));
        }
    }
}

/// What a resimulation found.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ResimReport {
    /// The re-run's folder.
    pub dir: String,
    /// SHA-256 of the recorded and the new sample stream (what lock-step determines: numbers,
    /// simulated time, channels, applied torque, flags; not the wall-clock stamps).
    pub sensor_sha256: [String; 2],
    /// The same of the command streams (numbers, torque, flags).
    pub command_sha256: [String; 2],
    /// The first sample number where the sample streams differ, if they do.
    pub sensor_first_divergent: Option<u64>,
    /// The first command number where the command streams differ.
    pub command_first_divergent: Option<u64>,
}

/// Feeds the recording's samples to the controller of `launch` (started here, in `launch`'s
/// namespace) as the recorded controller met them ([`plan::fates`]), and compares its answers
/// with the recorded ones.
pub fn open_loop(rec: &Recording, launch: &Launch, tolerance_nm: f64, timeout: Duration) -> Result<OpenLoopReport> {
    let end = PlantEnd::open(launch.namespace(), WaitMode::Spin)?;
    let mut controller = crate::session::start_controller(launch, controller::realtime::OnPlantEnd::Exit)?;
    handshake(&end, timeout.max(Duration::from_secs(30)))?;
    let commands: Vec<Command> = rec.commands.iter().map(|(_, c)| *c).collect();
    let fates = plan::fates(&rec.samples, &commands);
    let mut r = OpenLoopReport { tolerance_nm, ..OpenLoopReport::default() };
    let mut backlog: Vec<u64> = Vec::with_capacity(plan::CONTROLLER_BUFFER);
    for (s, fate) in rec.samples.iter().zip(fates) {
        let now = bridge::clock::now_ns();
        // Stamped now: the controller's legs are measured on this replay's clock.
        let sample = SensorSample { tick_time_ns: now, send_time_ns: now, ..*s };
        let old = match fate {
            Fate::Lost => {
                r.lost_as_recorded += 1;
                continue;
            }
            Fate::Skipped => {
                end.publish(&SensorSample { flags: s.flags | sensor_flags::BACKLOG, ..sample })?;
                (r.samples, r.skipped_as_recorded) = (r.samples + 1, r.skipped_as_recorded + 1);
                backlog.push(s.seq);
                continue;
            }
            Fate::Answered(old) => Some(old),
            Fate::Undetermined(why) => {
                r.undetermined.count(why, s.seq);
                None
            }
        };
        end.publish(&sample)?;
        r.samples += 1;
        let answer = await_answer(&end, s.seq, timeout, |seq| {
            if backlog.contains(&seq) {
                r.skips_differing += 1;
                r.first_skip_divergent_tick.get_or_insert(seq);
            }
        })?;
        backlog.clear();
        if let Some(old) = old {
            r.compare(s.seq, &answer, &old);
        }
    }
    r.unanswered_in_recording = r.skipped_as_recorded + r.lost_as_recorded + r.undetermined.total();
    // The end marker's number is the run's count of samples: the last one's, plus one.
    let count = rec.samples.last().map_or(0, |s| s.seq + 1);
    end.publish(&SensorSample { seq: count, flags: sensor_flags::END_OF_RUN, ..SensorSample::default() })?;
    if controller.wait_timeout(Duration::from_secs(10))?.is_none() {
        controller.stop(Duration::from_secs(2))?;
    }
    // A controller of the user's may write no summary; ours always does.
    let summary = launch.dir.join("controller.json");
    if summary.is_file() {
        let c: bridge::summary::ControllerSummary = bridge_runtime::files::read_json(&summary)?;
        r.replayed_samples_skipped = Some(c.samples_skipped);
    }
    r.share_outside = r.outside as f64 / r.compared.max(1) as f64;
    Ok(r)
}

/// Handshake samples until the controller answers one.
fn handshake(end: &PlantEnd, timeout: Duration) -> Result<()> {
    let start = Instant::now();
    let hello = SensorSample { flags: sensor_flags::HANDSHAKE, ..SensorSample::default() };
    while start.elapsed() < timeout {
        end.publish(&SensorSample { send_time_ns: bridge::clock::now_ns(), ..hello })?;
        let until = Instant::now() + Duration::from_millis(1);
        while Instant::now() < until {
            while let Some(c) = end.receive_command()? {
                if c.flags & command_flags::HANDSHAKE != 0 {
                    return Ok(());
                }
            }
            std::thread::sleep(Duration::from_micros(50));
        }
    }
    bail!("no controller answered within {timeout:?}")
}

/// The controller's answer to sample `seq` (spare handshake answers skipped); an answer to an
/// older sample goes to `other`.
fn await_answer(end: &PlantEnd, seq: u64, timeout: Duration, mut other: impl FnMut(u64)) -> Result<Command> {
    let start = Instant::now();
    loop {
        while let Some(c) = end.receive_command()? {
            if c.flags & command_flags::HANDSHAKE != 0 {
                continue;
            }
            if c.answers_seq == seq {
                return Ok(c);
            }
            other(c.answers_seq);
        }
        if start.elapsed() > timeout {
            bail!("the controller did not answer sample {seq} within {timeout:?}");
        }
        std::hint::spin_loop();
    }
}

/// A sample's part that lock-step determines (its wall-clock stamps left out), as bytes.
fn sample_key(s: &SensorSample) -> Vec<u8> {
    let values = std::iter::once(s.sim_time_s).chain(s.channels.as_array()).chain([s.applied_torque_nm]);
    let mut out = s.seq.to_le_bytes().to_vec();
    values.for_each(|v| out.extend(v.to_le_bytes()));
    out.extend(s.flags.to_le_bytes());
    out
}

/// A command's part that lock-step determines, as bytes.
fn command_key(c: &Command) -> Vec<u8> {
    let mut out = c.answers_seq.to_le_bytes().to_vec();
    out.extend(c.seq.to_le_bytes());
    out.extend(c.torque_demand_nm.to_le_bytes());
    out.extend(c.flags.to_le_bytes());
    out.extend(c.reserved.to_le_bytes());
    out
}

/// The SHA-256 of keys, and where two streams of keys first differ (by the number `at` gives).
fn compare<T>(a: &[T], b: &[T], key: fn(&T) -> Vec<u8>, at: fn(&T) -> u64) -> ([String; 2], Option<u64>) {
    let hash = |xs: &[T]| {
        let mut h = Sha256::new();
        xs.iter().for_each(|x| h.update(key(x)));
        h.finalize().iter().map(|b| format!("{b:02x}")).collect::<String>()
    };
    let first = a.iter().zip(b).find(|(x, y)| key(x) != key(y)).map(|(x, _)| at(x));
    let first = first.or_else(|| (a.len() != b.len()).then(|| a.len().min(b.len()) as u64));
    ([hash(a), hash(b)], first)
}

/// Compares a resimulation's recording with the original's.
pub fn compare_streams(old: &Recording, new: &Recording, dir: String) -> ResimReport {
    let (sensor_sha256, sensor_first_divergent) = compare(&old.samples, &new.samples, sample_key, |s| s.seq);
    let (old_c, new_c): (Vec<Command>, Vec<Command>) =
        (old.commands.iter().map(|c| c.1).collect(), new.commands.iter().map(|c| c.1).collect());
    let (command_sha256, command_first_divergent) = compare(&old_c, &new_c, command_key, |c| c.seq);
    ResimReport { dir, sensor_sha256, command_sha256, sensor_first_divergent, command_first_divergent }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_that_differ_are_found_at_their_first_difference_and_hash_apart() {
        let s = |seq: u64, f: f64| SensorSample {
            seq,
            applied_torque_nm: f,
            tick_time_ns: seq * 7,
            ..SensorSample::default()
        };
        let a = [s(0, 1.0), s(1, 1.0), s(2, 1.5)];
        // Other wall-clock stamps, the same run.
        let same: Vec<SensorSample> = a.iter().map(|x| SensorSample { tick_time_ns: 99, ..*x }).collect();
        let (h, first) = compare(&a, &same, sample_key, |x| x.seq);
        assert_eq!((h[0] == h[1], first), (true, None));
        let (h, first) = compare(&a, &[s(0, 1.0), s(1, 1.0 + 1e-15), s(2, 1.5)], sample_key, |x| x.seq);
        assert_eq!((h[0] == h[1], first), (false, Some(1)));
        assert_eq!(compare(&a, &a[..2], sample_key, |x| x.seq).1, Some(2));
    }
}
