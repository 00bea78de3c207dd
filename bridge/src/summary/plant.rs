//! The plant's summary (`plant.json`): its counts, latencies, the force it measured and the
//! faults it injected.

use serde::{Deserialize, Serialize};

use super::Percentiles;
use super::sum_counts;

/// The plant's latency figures, ns.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PlantLatency {
    /// From a sample's scheduled tick time to the arrival of the command answering it (on time
    /// or late): stalls of either side show here, nothing is left out (no coordinated omission).
    pub round_trip: Percentiles,
    /// Plant wake-up time minus scheduled tick time.
    pub wake_lateness: Percentiles,
    /// Time to advance the model one tick (in lock-step, timed on one tick in 16: its count is
    /// a sixteenth of the ticks).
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
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
        left == sum_counts(&[self.delivered, self.superseded, self.in_flight, self.dropped, self.burst_dropped])
    }
}

/// One sensor channel's injected faults' counts.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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

impl ForceSummary {
    /// The force on one line, as the plant and `hil run` print it: the force, and the paper's
    /// apparent stiffness (force over X) against the spring alone's.
    pub fn line(&self) -> String {
        let n = &self.net;
        format!(
            "transmitted force over {:.1} s at {} Hz: {:.1} N RMS; as the paper's apparent stiffness (force / X): {:.2} kN/mm RMS, {:.3} kN/mm fundamental; spring alone {:.1} kN/mm: reduction x{:.2} RMS, x{:.0} fundamental",
            self.measured_s,
            self.freq_hz,
            n.net_force_rms_n,
            n.apparent_stiffness_rms_kn_per_mm,
            n.apparent_stiffness_fundamental_kn_per_mm,
            n.spring_stiffness_kn_per_mm,
            n.rms_reduction,
            n.fundamental_reduction
        )
    }
}

/// A run's recording (`--record F.mcap`): what it holds, and what it could not take.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct RecordingSummary {
    /// The file.
    pub path: String,
    /// Samples written (every sample sent, unless `lost`).
    pub samples: u64,
    /// Commands written (every command received, unless `lost`).
    pub commands: u64,
    /// Loop events written.
    pub events: u64,
    /// Entries the recorder's full queue could not take (0 in a complete recording).
    pub lost: u64,
    /// Samples and commands not recorded on purpose: the paused windows of
    /// `--record-windows-s` (0 without).
    #[serde(default)]
    pub paused: u64,
    /// Why the file is not complete, if it is not.
    pub error: Option<String>,
    /// The CPU time of the recorder's thread (the file's writes), s: what the recording took
    /// from the machine's cores beside the loop's own copies. `None` where not measured.
    #[serde(default)]
    pub writer_cpu_s: Option<f64>,
}

/// A change of the excitation timeline, as the plant applied it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TimelineChange {
    /// Its place in the timeline file, from 1.
    pub change: usize,
    /// Its name in the file, if it has one.
    pub name: Option<String>,
    /// The tick it took effect at: the first whose step follows it (sample `tick` is the first
    /// to show it).
    pub tick: u64,
    /// When that tick's step starts, s of simulated time: `tick` periods.
    pub at_s: f64,
}

/// What `plant run` writes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// Commands numbered below the command before them (a new controller counting from 0, or an
    /// old command replayed): none while one controller serves the run.
    #[serde(default)]
    pub command_restarts: u64,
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
    /// The excitation timeline's changes (`--timeline`), each with the tick it took effect at.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub timeline: Vec<TimelineChange>,
    /// Each live change of the plant's parameters (`hil tune set`: the excitation's frequency
    /// and amplitude, the safe torque), with the tick it applied from, in order; the first
    /// [`crate::params::MAX_CHANGES_LISTED`].
    #[serde(default)]
    pub parameter_changes: Vec<crate::params::ParameterChange>,
    /// Changes applied beyond those listed.
    #[serde(default)]
    pub parameter_changes_not_listed: u64,
    /// Parameter requests refused (an unknown name, a value out of range, a tick passed, an
    /// excitation that cannot change).
    #[serde(default)]
    pub parameter_requests_refused: u64,
    /// Parameter replies or change announcements that could not be sent, and requests that
    /// could not be read.
    #[serde(default)]
    pub parameter_replies_lost: u64,
    /// The run's recording (`--record`), when it had one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recording: Option<RecordingSummary>,
    /// Scheduled time of tick 0, CLOCK_MONOTONIC ns (real time only): tick k is due at
    /// `first_tick_ns + k·period_ns`, plus the stall time before it.
    #[serde(default)]
    pub first_tick_ns: Option<u64>,
    /// The tick period, ns (real time only).
    #[serde(default)]
    pub period_ns: Option<u64>,
    /// The first 4096 stalls of the plant's process (real time): the tick after each, and the
    /// tick slots it skipped (tick k was due at `first_tick_ns + (k + the slots skipped before
    /// it)·period_ns`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stall_log: Vec<[u64; 2]>,
    /// Notes on the set-up (pinning, priorities, fall-backs).
    pub notes: Vec<String>,
    /// Why the run failed, when it did (the counts are those until then).
    #[serde(default)]
    pub error: Option<String>,
}
