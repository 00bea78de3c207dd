//! What the processes write at the end of a run, one definition for the writer and every reader
//! (`hil`, the tests, scripts): the plant's, the controller's and viz's summaries (JSON), the
//! excitation periods the plant records (`periods.csv`), and the one check that the two sides'
//! counts add up ([`Accounting`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::files::{self, FileError};
use crate::latency::Percentiles;

/// The plant's latency figures, ns.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlantLatency {
    /// From a sample's scheduled tick time to the arrival of the command answering it (on time
    /// or late): stalls of either side show here, nothing is left out (no coordinated omission).
    pub round_trip: Percentiles,
    /// Plant wake-up time minus scheduled tick time.
    pub wake_lateness: Percentiles,
    /// Time to advance the model one tick.
    pub step: Percentiles,
    /// Sample send to controller receive (same-machine clocks only).
    pub sensor_leg: Percentiles,
    /// Command send to plant receive (same-machine clocks only).
    pub command_leg: Percentiles,
    /// Controller receive to controller send, as the controller stamped it.
    pub controller_compute: Percentiles,
    /// The delay an injected fault added to each command on top of its round trip (in whole
    /// ticks), apart from the measured latencies above.
    #[serde(default)]
    pub injected_delay: Percentiles,
}

/// What the injected faults did (`plant run --faults`): every count is the injection's, none is
/// the transport's (`lost_commands`, `deadline_misses` and `late_commands` stay the bridge's own).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FaultSummary {
    /// The scenario file.
    pub scenario: String,
    /// Its seed.
    pub seed: u64,
    /// The scenario as it was applied.
    pub applied: serde_json::Value,
    /// The command path's counts, when it had faults.
    pub command: Option<CommandFaultCounts>,
    /// Each sensor channel with faults, and its counts.
    pub sensors: Vec<SensorFaultCounts>,
    /// Samples withheld from the controller by its input stalls.
    pub samples_withheld: u64,
}

/// The injected command path's counts. Every command that entered is delivered, superseded,
/// dropped or still in flight at the end: `entered - dropped - burst_dropped + duplicated =
/// delivered + superseded + in_flight`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CommandFaultCounts {
    /// The fixed delay, ticks.
    pub delay_ticks: u64,
    /// Commands that came on time and entered the injected path.
    pub entered: u64,
    /// Dropped at random (the good state of the burst model).
    pub dropped: u64,
    /// Dropped in a burst (the bad state).
    pub burst_dropped: u64,
    /// Bursts: entries into the bad state.
    pub bursts: u64,
    /// Copies delivered a tick after the original.
    pub duplicated: u64,
    /// Delivered a tick late, after the next command.
    pub reordered: u64,
    /// Applied by the drive.
    pub delivered: u64,
    /// Never applied: another command reached the drive in the same tick and won (the newest,
    /// or the one that came late).
    pub superseded: u64,
    /// Still in the delay line when the run ended.
    pub in_flight: u64,
    /// Ticks at which the drive had no new command (`missing`: it held the last or applied zero).
    pub empty_ticks: u64,
    /// `hold` or `zero`.
    pub missing: String,
}

impl FaultSummary {
    /// What was injected, in lines for a terminal (`plant run` and `hil run` print them);
    /// `injected_delay` is the summary's `latency_ns.injected_delay`.
    pub fn lines(&self, injected_delay: &Percentiles) -> Vec<String> {
        let mut out = vec![format!(
            "faults injected ({}, seed {}), none of them counted as the transport's:",
            self.scenario, self.seed
        )];
        if let Some(c) = &self.command {
            out.push(format!(
                "  commands: {} entered, {} dropped, {} dropped in {} bursts, {} duplicated, {} reordered, {} superseded, {} delivered, {} in flight; {} ticks without a new command ({})",
                c.entered,
                c.dropped,
                c.burst_dropped,
                c.bursts,
                c.duplicated,
                c.reordered,
                c.superseded,
                c.delivered,
                c.in_flight,
                c.empty_ticks,
                c.missing
            ));
            out.push(format!(
                "  injected delay: {} ticks fixed; p50 {:.3} ms, max {:.3} ms (apart from the measured round trip)",
                c.delay_ticks,
                injected_delay.p50 as f64 * 1e-6,
                injected_delay.max as f64 * 1e-6
            ));
        }
        for c in &self.sensors {
            out.push(format!(
                "  {}: faulty in {} samples ({} dropouts, {} saturated, {} stuck)",
                c.channel, c.samples, c.dropouts, c.saturated, c.stuck
            ));
        }
        if self.samples_withheld > 0 {
            out.push(format!("  controller's input stalled: {} samples withheld", self.samples_withheld));
        }
        out
    }
}

impl CommandFaultCounts {
    /// Whether the counts add up: every command that entered the path was delivered,
    /// superseded, dropped or is in flight.
    pub fn balanced(&self) -> bool {
        let left = u128::from(self.entered) + u128::from(self.duplicated);
        left == sum(&[self.delivered, self.superseded, self.in_flight, self.dropped, self.burst_dropped])
    }
}

/// One sensor channel's injected faults' counts.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SensorFaultCounts {
    /// The channel (as `Channels::NAMES`).
    pub channel: String,
    /// Samples its faults were active in.
    pub samples: u64,
    /// Readings that dropped out (read 0).
    pub dropouts: u64,
    /// Readings the injected saturation clipped.
    pub saturated: u64,
    /// Readings held at `stuck_at`.
    pub stuck: u64,
}

/// The paper's figures of the net transmitted force F_Ne over whole periods (Section 5), one
/// definition for the real-time run ([`ForceSummary`]) and the in-process simulation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct NetForce {
    /// √2·RMS(F_Ne − mean)/X, kN/mm.
    pub apparent_stiffness_rms_kn_per_mm: f64,
    /// |F_Ne at f|/X, kN/mm.
    pub apparent_stiffness_fundamental_kn_per_mm: f64,
    /// The flex plate alone, k, kN/mm.
    pub spring_stiffness_kn_per_mm: f64,
    /// RMS of F_Ne about its mean, N.
    pub net_force_rms_n: f64,
    /// Amplitude of the fundamental of F_Ne, N.
    pub net_force_fundamental_n: f64,
    /// Phase of that fundamental relative to x = X·sin(2πft), degrees.
    pub fundamental_phase_deg: f64,
    /// The spring alone's RMS (k·X/√2) over the net force's RMS.
    pub rms_reduction: f64,
    /// The spring alone's fundamental (k·X) over the net force's.
    pub fundamental_reduction: f64,
}

/// The transmitted force over the run (after settling), the paper's measures.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ForceSummary {
    /// Excitation frequency, Hz.
    pub freq_hz: f64,
    /// Excitation amplitude X, mm.
    pub amplitude_mm: f64,
    /// Whole periods measured, s.
    pub measured_s: f64,
    /// The net force's figures.
    #[serde(flatten)]
    pub net: NetForce,
    /// Mean of the torque the drive applied, N·m.
    pub torque_mean_nm: f64,
    /// Amplitude of the applied torque's fundamental, N·m.
    pub torque_amplitude_nm: f64,
    /// Its phase relative to x = X·sin(2πft), degrees.
    pub torque_phase_deg: f64,
}

/// What `plant run` writes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlantSummary {
    /// Namespace of the services.
    pub namespace: String,
    /// Process id.
    pub pid: u32,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Whether the plant ran in lock-step (waiting for each command).
    pub lockstep: bool,
    /// Wait mode.
    pub wait: String,
    /// Wall time of the loop, s.
    pub duration_s: f64,
    /// Simulated time at the end, s.
    pub sim_time_s: f64,
    /// Ticks run.
    pub cycles: u64,
    /// Samples published (the end-of-run marker not included).
    pub samples_sent: u64,
    /// Samples published while no subscriber was connected.
    pub samples_undelivered: u64,
    /// Commands received, whatever became of them.
    pub commands_received: u64,
    /// Commands applied at the tick they were due.
    pub on_time_commands: u64,
    /// Ticks whose command had not arrived in time (the last command was held).
    pub deadline_misses: u64,
    /// Commands that arrived after their deadline (counted, never applied).
    pub late_commands: u64,
    /// Commands refused: non-finite, out of range, answering a sample never sent, carrying an
    /// unknown flag bit, the handshake bit (other than a handshake answer) or a non-zero
    /// `reserved`.
    pub rejected_commands: u64,
    /// Commands that repeated the last command's number (never applied twice).
    #[serde(default)]
    pub duplicate_commands: u64,
    /// Commands lost in transport (gaps in the command sequence).
    pub lost_commands: u64,
    /// Ticks run in safe state (controller absent or silent, and the first tick, which nothing
    /// answers yet).
    pub safe_state_ticks: u64,
    /// Times the loop was broken: the controller missed enough deadlines in a row for the plant
    /// to go to its safe torque.
    pub outages: u64,
    /// Total time the loop was broken, s (from the first missed deadline to the first answer on
    /// time again).
    pub broken_s: f64,
    /// The longest outage, s.
    pub longest_outage_s: f64,
    /// Outages in which the controller's process was found dead (killed, crashed) or gone in
    /// the node registry.
    pub controller_deaths: u64,
    /// Lock-step only: steps per second across the processes.
    pub lockstep_steps_per_s: Option<f64>,
    /// What carried the loop, as found at the handshake: `iceoryx2` (one domain), or `iceoryx2 +
    /// zenoh relay` (a relay in the plant's domain stood in for the controller).
    #[serde(default)]
    pub transport: String,
    /// Answers whose one-way legs (`latency_ns.sensor_leg`, `command_leg`,
    /// `controller_compute`) were left out because the controller's stamps are not on the
    /// plant's clock (a controller on another host, or one that does not stamp); the round trip,
    /// on the plant's clock alone, counts every answer.
    #[serde(default)]
    pub legs_left_out: u64,
    /// Digest of every published sample's channels ([`crate::ChannelDigest`]), hex.
    pub channels_digest: String,
    /// Ticks in which the drive limited the torque.
    pub saturated_ticks: u64,
    /// The largest |torque| the drive applied in the run, N·m.
    #[serde(default)]
    pub peak_torque_nm: f64,
    /// Ticks outside the model's envelope (a pressure beyond the sensors' range, a force beyond
    /// the load cell's, a non-finite state): what the samples said there is not the rig's.
    #[serde(default)]
    pub envelope_ticks: u64,
    /// Stalls: times the plant's process woke more than a few periods after a tick was due (it
    /// was stopped, or the host paused it) and resumed its schedule at the current time instead
    /// of replaying the missed ticks. The first sample after each is flagged `STALLED`.
    #[serde(default)]
    pub stalls: u64,
    /// The tick slots the stalls skipped (not run, not sent, not counted as misses).
    #[serde(default)]
    pub stalled_ticks: u64,
    /// The time the stalls skipped, s (`stalled_ticks` periods).
    #[serde(default)]
    pub stall_s: f64,
    /// Samples not sent because an injected fault stalled the controller's input (the
    /// controller counts them among its lost: `samples_sent + samples_withheld = controller
    /// received + lost + before join`). Not in `samples_sent`.
    #[serde(default)]
    pub samples_withheld: u64,
    /// The faults injected, when a scenario was given (`plant run --faults`).
    #[serde(default)]
    pub faults: Option<FaultSummary>,
    /// Latency histograms' percentiles, ns.
    pub latency_ns: PlantLatency,
    /// The transmitted force, when the run was long enough to measure it.
    pub force: Option<ForceSummary>,
    /// Excitation periods recorded in `periods.csv` (one line per period of x).
    pub periods_recorded: u64,
    /// Periods not recorded because the preallocated log was full.
    pub periods_dropped: u64,
    /// Scheduled time of tick 0, CLOCK_MONOTONIC ns (real time only): tick k is due at
    /// `first_tick_ns + k·period_ns`, plus the stall time before it.
    #[serde(default)]
    pub first_tick_ns: Option<u64>,
    /// The tick period, ns (real time only).
    #[serde(default)]
    pub period_ns: Option<u64>,
    /// Notes on the set-up (pinning, priorities, fall-backs).
    pub notes: Vec<String>,
    /// Why the run failed, when it did (the counts are those until then).
    #[serde(default)]
    pub error: Option<String>,
}

/// The controller's latency figures, ns.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ControllerLatency {
    /// Sample receive to command send.
    pub compute: Percentiles,
    /// Sample send (plant clock) to receive (same-machine clocks only).
    pub sensor_leg: Percentiles,
}

/// What `controller run` writes (and any controller built on its runner; a controller of the
/// user's own may leave fields out: they read as 0).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ControllerSummary {
    /// Namespace of the services.
    pub namespace: String,
    /// Process id.
    pub pid: u32,
    /// Controller mode.
    pub mode: String,
    /// Wait mode.
    pub wait: String,
    /// Samples received (answered or skipped).
    pub samples_received: u64,
    /// Samples lost in transport (gaps in the sequence, up to the plant's end-of-run marker).
    pub samples_lost: u64,
    /// Samples sent before this controller joined the plant's run.
    pub samples_before_join: u64,
    /// Samples received but not answered: a newer one was already there, or the plant's run
    /// ended before the answer.
    pub samples_skipped: u64,
    /// Samples that repeated the last one's number (not answered again): `samples_received =
    /// commands_sent + samples_skipped + samples_duplicate`.
    #[serde(default)]
    pub samples_duplicate: u64,
    /// Commands sent.
    pub commands_sent: u64,
    /// Samples refused (a non-finite channel, an unknown flag bit): the last output was held.
    pub inputs_rejected: u64,
    /// Commands the controller limited itself.
    pub outputs_limited: u64,
    /// Plant runs seen (a restarted plant starts a new one).
    pub plant_runs: u64,
    /// End-of-run markers received.
    pub end_markers: u64,
    /// Plants that went silent and were found dead or gone (no end-of-run marker).
    pub plant_losses: u64,
    /// What carried the loop, as found at the end: `iceoryx2`, or `iceoryx2 + zenoh relay` (a
    /// relay in this domain stood in for the plant).
    pub transport: String,
    /// Latency percentiles, ns.
    pub latency_ns: ControllerLatency,
    /// Notes on the set-up.
    pub notes: Vec<String>,
    /// Why the run failed, when it did (the counts are those until then).
    pub error: Option<String>,
}

/// An error and its causes on one line (`a: b: c`), for a summary's `error` field.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

/// How the plant's and the controller's counts add up: every sample and every command is
/// accounted for when all four identities hold:
/// `cycles = on_time + deadline_misses`, `commands_received = on_time + late + rejected + duplicate`,
/// `samples_sent + withheld = controller received + lost + before_join`, `commands_sent = plant
/// received + lost`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Accounting {
    /// Samples the plant sent.
    pub samples_sent: u64,
    /// Samples the controller received.
    pub samples_received: u64,
    /// Samples lost on the way: the controller's gaps, less the samples an injected stall
    /// withheld.
    pub samples_lost: u64,
    /// Samples an injected input stall withheld (the controller saw them as gaps).
    #[serde(default)]
    pub samples_withheld: u64,
    /// Samples sent before the controller joined.
    pub samples_before_join: u64,
    /// Samples the controller received and did not answer: a newer one was already waiting (it
    /// answers the newest), or the run ended first.
    #[serde(default)]
    pub samples_skipped: u64,
    /// Commands the controller sent.
    pub commands_sent: u64,
    /// Commands the plant received.
    pub commands_received: u64,
    /// Commands lost on the way (gaps).
    pub commands_lost: u64,
    /// Whether every identity holds ([`Accounting::imbalances`] is empty).
    pub accounted: bool,
}

/// The sum of counts, in u128 so that no peer's numbers can overflow it.
fn sum(counts: &[u64]) -> u128 {
    counts.iter().map(|&x| u128::from(x)).sum()
}

/// One accounting identity that does not hold: `left` should equal `right`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Imbalance {
    /// The identity, in words.
    pub identity: &'static str,
    /// Its left side.
    pub left: u64,
    /// Its right side (summed without overflow).
    pub right: u128,
}

impl std::fmt::Display for Imbalance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {} != {}", self.identity, self.left, self.right)
    }
}

impl Accounting {
    /// The counts of one run's two sides, checked.
    pub fn of(p: &PlantSummary, c: &ControllerSummary) -> Self {
        Self {
            samples_sent: p.samples_sent,
            samples_received: c.samples_received,
            samples_lost: c.samples_lost.saturating_sub(p.samples_withheld),
            samples_withheld: p.samples_withheld,
            samples_before_join: c.samples_before_join,
            samples_skipped: c.samples_skipped,
            commands_sent: c.commands_sent,
            commands_received: p.commands_received,
            commands_lost: p.lost_commands,
            accounted: Self::imbalances(p, c).is_empty(),
        }
    }

    /// The plant's side alone, where the controller wrote no summary (a user's controller may
    /// not): the controller's counts are 0 and `accounted` says whether the plant's own two
    /// identities hold.
    pub fn plant_only(p: &PlantSummary) -> Self {
        Self {
            samples_sent: p.samples_sent,
            samples_received: 0,
            samples_lost: 0,
            samples_withheld: p.samples_withheld,
            samples_before_join: 0,
            samples_skipped: 0,
            commands_sent: 0,
            commands_received: p.commands_received,
            commands_lost: p.lost_commands,
            accounted: Self::plant_imbalances(p).is_empty(),
        }
    }

    /// The plant's own identities that do not hold (ticks, and received commands).
    pub fn plant_imbalances(p: &PlantSummary) -> Vec<Imbalance> {
        [
            ("cycles = on time + deadline misses", p.cycles, sum(&[p.on_time_commands, p.deadline_misses])),
            (
                "commands received = on time + late + rejected + duplicate",
                p.commands_received,
                sum(&[p.on_time_commands, p.late_commands, p.rejected_commands, p.duplicate_commands]),
            ),
        ]
        .into_iter()
        .filter(|(_, left, right)| u128::from(*left) != *right)
        .map(|(identity, left, right)| Imbalance { identity, left, right })
        .collect()
    }

    /// Every identity between the two sides (and the plant's own) that does not hold.
    pub fn imbalances(p: &PlantSummary, c: &ControllerSummary) -> Vec<Imbalance> {
        let mut out = Self::plant_imbalances(p);
        for (identity, left, right) in [
            (
                "samples sent + withheld = controller received + lost + before join",
                p.samples_sent.saturating_add(p.samples_withheld),
                sum(&[c.samples_received, c.samples_lost, c.samples_before_join]),
            ),
            ("commands sent = plant received + lost", c.commands_sent, sum(&[p.commands_received, p.lost_commands])),
        ] {
            if u128::from(left) != right {
                out.push(Imbalance { identity, left, right });
            }
        }
        out.extend(Self::controller_imbalances(c));
        out
    }

    /// viz's identity against the plant's run it watched from the start, if it does not hold:
    /// every sample sent reached it, was lost on its way or came before it joined (a duplicate
    /// is counted among those received as well).
    pub fn viz_imbalances(p: &PlantSummary, v: &VizSummary) -> Vec<Imbalance> {
        let right = sum(&[v.samples_received, v.samples_lost, v.samples_before_join]);
        let left = p.samples_sent.saturating_add(p.samples_withheld).saturating_add(v.samples_duplicate);
        (u128::from(left) != right)
            .then_some(Imbalance {
                identity: "samples sent + withheld + viz duplicate = viz received + lost + before join",
                left,
                right,
            })
            .into_iter()
            .collect()
    }

    /// The controller's own identity, if it does not hold (every sample received was answered,
    /// skipped for a newer one, or a duplicate).
    pub fn controller_imbalances(c: &ControllerSummary) -> Vec<Imbalance> {
        let right = sum(&[c.commands_sent, c.samples_skipped, c.samples_duplicate]);
        (u128::from(c.samples_received) != right)
            .then_some(Imbalance {
                identity: "controller received = commands sent + skipped + duplicate",
                left: c.samples_received,
                right,
            })
            .into_iter()
            .collect()
    }
}

/// What `hil relay` writes: what it carried each way, what it dropped and why, and the link.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RelaySummary {
    /// Namespace of the services.
    pub namespace: String,
    /// The local domain (empty: iceoryx2's default).
    pub domain: String,
    /// `plant` or `controller`: the peer in the local domain.
    pub side: String,
    /// What carried the loop between the relays (`zenoh`).
    pub transport: String,
    /// The Zenoh endpoint, with `listen` or `connect`.
    pub endpoint: String,
    /// Process id.
    pub pid: u32,
    /// Wall time, s.
    pub duration_s: f64,
    /// The local peer's messages, out to the remote relay.
    pub outbound: RelayDirection,
    /// The remote relay's messages, into the local domain.
    pub inbound: RelayDirection,
    /// Time an inbound message spent in this relay (from Zenoh's delivery to the local publish,
    /// on Zenoh's thread: the relay queues nothing), ns.
    pub residence_ns: Percentiles,
    /// Times the remote relay joined, and times the link to it was lost.
    pub links: u64,
    /// See `links`.
    pub link_losses: u64,
    /// Times the remote peer appeared (a stand-in was made for it), and went.
    pub remote_peer_joins: u64,
    /// See `remote_peer_joins`.
    pub remote_peer_losses: u64,
    /// Why the relay failed, when it did (the counts are those until then).
    pub error: Option<String>,
}

/// One direction of a relay. Every message it took is forwarded or dropped for one reason:
/// `received = forwarded + dropped_no_peer + send_errors + malformed`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RelayDirection {
    /// The type carried, with its layout version.
    pub type_name: String,
    /// Messages taken (handshakes and the end-of-run marker included).
    pub received: u64,
    /// Handed on (put on the link, or published into the domain).
    pub forwarded: u64,
    /// Of `received`, handshake messages.
    pub handshakes: u64,
    /// Gaps in the sequence as the relay received it: lost before it (the local subscription
    /// overflowed, or the link lost them), each gap counted by the messages it skips.
    pub gaps: u64,
    /// Dropped: no peer to hand them to (inbound before the remote peer's stand-in exists).
    pub dropped_no_peer: u64,
    /// Dropped: the link or the local transport refused them.
    pub send_errors: u64,
    /// Dropped: not the size of the type.
    pub malformed: u64,
}

impl RelayDirection {
    /// Whether every message taken is forwarded or counted as dropped.
    pub fn balanced(&self) -> bool {
        self.received == self.forwarded + self.dropped_no_peer + self.send_errors + self.malformed
    }
}

/// What `viz` writes: what the live view received and did.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct VizSummary {
    /// Sensor samples received.
    pub samples_received: u64,
    /// Samples lost (gaps in the sequence: the view fell behind, the loop did not wait).
    pub samples_lost: u64,
    /// Samples sent before the view joined a run.
    pub samples_before_join: u64,
    /// Samples that repeated the last one's number (drawn once).
    #[serde(default)]
    pub samples_duplicate: u64,
    /// Samples with a flag bit this build does not know (not drawn).
    #[serde(default)]
    pub samples_rejected: u64,
    /// Samples folded into display buckets (decimated mode): drawn as min/max, not lost.
    pub samples_decimated: u64,
    /// Rows logged per channel.
    pub rows_logged: u64,
    /// Commands received.
    pub commands_received: u64,
    /// Commands lost (gaps in their sequence: the view fell behind).
    pub commands_lost: u64,
    /// Commands that repeated the last one's number.
    #[serde(default)]
    pub commands_duplicate: u64,
    /// Deadline misses flagged in the samples received.
    pub deadline_misses_seen: u64,
    /// Runs of the plant seen.
    pub plant_runs: u64,
    /// Whether every sample was logged (full rate) or decimated.
    pub full_rate: bool,
    /// Display rate of the decimated view, Hz of simulated time.
    pub display_hz: f64,
    /// Wakes that landed in the loop's idle gap.
    pub gap_wakes: u64,
    /// Wakes that came too late for their gap and waited for the next one.
    pub late_wakes: u64,
    /// Wakes without a usable gap (no schedule known yet, lock-step, or a period too short).
    pub ungapped_wakes: u64,
    /// Wakes whose work ran past the end of their gap.
    pub overran_wakes: u64,
    /// The longest work of one wake, µs.
    pub longest_wake_us: f64,
}

impl VizSummary {
    /// The counts in one line.
    pub fn line(&self) -> String {
        format!(
            "viz: {} samples received, {} lost, {} before joining, {} duplicate, {} rejected, {} decimated into {} rows; {} commands received, {} lost, {} duplicate; {} deadline misses seen; {} wakes in the loop's gap, {} late, {} without a gap, {} overran (longest {:.0} µs)",
            self.samples_received,
            self.samples_lost,
            self.samples_before_join,
            self.samples_duplicate,
            self.samples_rejected,
            self.samples_decimated,
            self.rows_logged,
            self.commands_received,
            self.commands_lost,
            self.commands_duplicate,
            self.deadline_misses_seen,
            self.gap_wakes,
            self.late_wakes,
            self.ungapped_wakes,
            self.overran_wakes,
            self.longest_wake_us
        )
    }
}

/// One period of the excitation (between upward zero crossings of x), a row of `periods.csv`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PeriodRecord {
    /// Simulated time at the end of the period, s.
    pub end_s: f64,
    /// 1 / the period's length, Hz.
    pub freq_hz: f64,
    /// Amplitude of the net force's fundamental over the period, N.
    pub force_fundamental_n: f64,
    /// RMS of the net force about its mean over the period, N.
    pub force_rms_n: f64,
    /// Mean applied torque over the period, N·m.
    pub torque_mean_nm: f64,
    /// Amplitude of the applied torque's fundamental over the period, N·m.
    pub torque_amplitude_nm: f64,
}

impl PeriodRecord {
    /// The file's name in a run folder.
    pub const FILE: &'static str = "periods.csv";
    /// Its header line: the field names, in order.
    pub const HEADER: &'static str = "end_s,freq_hz,force_fundamental_n,force_rms_n,torque_mean_nm,torque_amplitude_nm";

    fn fields(&self) -> [f64; 6] {
        [
            self.end_s,
            self.freq_hz,
            self.force_fundamental_n,
            self.force_rms_n,
            self.torque_mean_nm,
            self.torque_amplitude_nm,
        ]
    }

    /// Writes records as CSV with [`Self::HEADER`], whole.
    pub fn write_csv(path: &Path, records: &[Self]) -> Result<(), FileError> {
        let mut text = String::with_capacity(64 * (records.len() + 1));
        text.push_str(Self::HEADER);
        text.push('\n');
        for r in records {
            let row: Vec<String> = r.fields().iter().map(f64::to_string).collect();
            text.push_str(&row.join(","));
            text.push('\n');
        }
        files::write_atomic(path, text.as_bytes())
    }

    /// Reads what [`Self::write_csv`] wrote; a wrong header or a bad number is an error naming
    /// its line, never a silently dropped row.
    pub fn read_csv(path: &Path) -> Result<Vec<Self>, FileError> {
        let text = std::fs::read_to_string(path).map_err(|e| FileError::io("reading", path, e))?;
        let mut lines = text.lines();
        if lines.next() != Some(Self::HEADER) {
            return Err(FileError::parse(path, format!("line 1 is not the header `{}`", Self::HEADER)));
        }
        lines
            .enumerate()
            .map(|(i, line)| Self::parse_row(line).map_err(|e| FileError::parse(path, format!("line {}: {e}", i + 2))))
            .collect()
    }

    fn parse_row(line: &str) -> Result<Self, String> {
        let mut v = [0.0; 6];
        let mut cols = line.split(',');
        for slot in &mut v {
            let col = cols.next().ok_or("too few columns")?;
            *slot = col.parse().map_err(|_| format!("`{col}` is not a number"))?;
        }
        if cols.next().is_some() {
            return Err("too many columns".into());
        }
        let [end_s, freq_hz, force_fundamental_n, force_rms_n, torque_mean_nm, torque_amplitude_nm] = v;
        Ok(Self { end_s, freq_hz, force_fundamental_n, force_rms_n, torque_mean_nm, torque_amplitude_nm })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periods_round_trip_and_a_bad_row_is_an_error() {
        let dir = std::env::temp_dir().join(format!("bridge-periods-{}", std::process::id()));
        let path = dir.join(PeriodRecord::FILE);
        let r = PeriodRecord {
            end_s: 0.05,
            freq_hz: 20.0,
            force_fundamental_n: 1e-3,
            force_rms_n: 12.5,
            torque_mean_nm: 1.0,
            torque_amplitude_nm: 0.575,
        };
        PeriodRecord::write_csv(&path, &[r, r]).unwrap();
        assert_eq!(PeriodRecord::read_csv(&path).unwrap(), vec![r, r]);
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replacen("20", "x", 1)).unwrap();
        let err = PeriodRecord::read_csv(&path).unwrap_err();
        let cause = std::error::Error::source(&err).map(ToString::to_string).unwrap_or_default();
        assert!(cause.contains("line 2") && cause.contains("`x`"), "{err}: {cause}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn accounting_names_the_identity_that_fails() {
        let p = PlantSummary {
            cycles: 10,
            samples_sent: 10,
            on_time_commands: 9,
            deadline_misses: 1,
            commands_received: 9,
            ..PlantSummary::default()
        };
        let c = ControllerSummary {
            samples_received: 10,
            commands_sent: 9,
            samples_skipped: 1,
            ..ControllerSummary::default()
        };
        assert!(Accounting::of(&p, &c).accounted);
        let unanswered = ControllerSummary { samples_skipped: 0, ..c.clone() };
        let broken = Accounting::controller_imbalances(&unanswered);
        assert!(broken.len() == 1 && broken[0].to_string().starts_with("controller received"), "{broken:?}");
        let lossy = ControllerSummary { commands_sent: 10, samples_skipped: 0, ..c.clone() };
        let broken = Accounting::imbalances(&p, &lossy);
        assert_eq!(broken.len(), 1);
        assert!(broken[0].to_string().starts_with("commands sent"), "{}", broken[0]);
        assert!(!Accounting::of(&p, &lossy).accounted);
        let huge = PlantSummary { on_time_commands: u64::MAX, deadline_misses: u64::MAX, ..p };
        assert_eq!(Accounting::plant_imbalances(&huge).len(), 2, "sums do not overflow");
    }
}
