//! The summaries the plant and the controller write at the end of a run (JSON), which `hil`
//! collects. One definition for writer and reader.

use serde::{Deserialize, Serialize};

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
}

/// The transmitted force over the run (after settling), the paper's measures.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // names carry meaning and unit
pub struct ForceSummary {
    pub freq_hz: f64,
    pub amplitude_mm: f64,
    pub measured_s: f64,
    pub apparent_stiffness_rms_kn_per_mm: f64,
    pub apparent_stiffness_fundamental_kn_per_mm: f64,
    pub spring_stiffness_kn_per_mm: f64,
    pub net_force_rms_n: f64,
    /// Amplitude of the net force's fundamental, N.
    pub net_force_fundamental_n: f64,
    /// Its phase relative to x, degrees.
    pub fundamental_phase_deg: f64,
    pub rms_reduction: f64,
    pub fundamental_reduction: f64,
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
    /// Commands refused: non-finite, out of range, or answering a sample never sent.
    pub rejected_commands: u64,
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
    /// Digest of every published sample's channels ([`crate::ChannelDigest`]), hex.
    pub channels_digest: String,
    /// Ticks in which the drive limited the torque.
    pub saturated_ticks: u64,
    /// Latency histograms' percentiles, ns.
    pub latency_ns: PlantLatency,
    /// The transmitted force, when the run was long enough to measure it.
    pub force: Option<ForceSummary>,
    /// Excitation periods recorded in `periods.csv` (one line per period of x).
    pub periods_recorded: u64,
    /// Periods not recorded because the preallocated log was full.
    pub periods_dropped: u64,
    /// Scheduled time of tick 0, CLOCK_MONOTONIC ns (real time only): tick k is due at
    /// `first_tick_ns + k·period_ns`.
    #[serde(default)]
    pub first_tick_ns: Option<u64>,
    /// The tick period, ns (real time only).
    #[serde(default)]
    pub period_ns: Option<u64>,
    /// Notes on the set-up (pinning, priorities, fall-backs).
    pub notes: Vec<String>,
}

impl PlantSummary {
    /// Whether every tick and every received command is accounted for.
    pub fn accounted(&self) -> bool {
        self.cycles == self.on_time_commands + self.deadline_misses
            && self.commands_received == self.on_time_commands + self.late_commands + self.rejected_commands
    }
}

/// The controller's latency figures, ns.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ControllerLatency {
    /// Sample receive to command send.
    pub compute: Percentiles,
    /// Sample send (plant clock) to receive (same-machine clocks only).
    pub sensor_leg: Percentiles,
}

/// What `controller run` writes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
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
    /// Samples received but not answered because a newer one was already there.
    pub samples_skipped: u64,
    /// Commands sent.
    pub commands_sent: u64,
    /// Samples refused (non-finite channels): the last output was held.
    pub inputs_rejected: u64,
    /// Commands the controller limited itself.
    pub outputs_limited: u64,
    /// Plant runs seen (a restarted plant starts a new one).
    pub plant_runs: u64,
    /// End-of-run markers received.
    pub end_markers: u64,
    /// Plants that went silent and were found dead or gone (no end-of-run marker).
    pub plant_losses: u64,
    /// Latency percentiles, ns.
    pub latency_ns: ControllerLatency,
    /// Notes on the set-up.
    pub notes: Vec<String>,
}
