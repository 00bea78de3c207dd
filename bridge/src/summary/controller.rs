//! The controller's summary (`controller.json`), written by our runner and the Python package.

use serde::{Deserialize, Serialize};

use super::Percentiles;

/// The controller's latency figures, ns.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ControllerLatency {
    /// Sample receive to command send.
    pub compute: Percentiles,
    /// Sample send (plant clock) to receive (same-machine clocks only).
    pub sensor_leg: Percentiles,
}

/// What `controller run` writes (and any controller built on its runner; a controller of the
/// user's own may leave fields out: they read as 0).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// Non-finite demands of the control law the runner refused: the last torque went instead,
    /// flagged output-limited (so these are among `outputs_limited` too).
    #[serde(default)]
    pub demands_refused: u64,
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
    /// Each live change of a parameter (`hil tune set`), with the tick it applied from, in
    /// order; the first [`crate::params::MAX_CHANGES_LISTED`].
    pub parameter_changes: Vec<crate::params::ParameterChange>,
    /// Changes applied beyond those listed.
    pub parameter_changes_not_listed: u64,
    /// Parameter requests refused (an unknown name, a value out of range, a tick passed).
    pub parameter_requests_refused: u64,
    /// Parameter replies or change announcements that could not be sent (the asker gone, or its
    /// buffer full), and requests that could not be read.
    pub parameter_replies_lost: u64,
    /// An FMU controller's failed steps (an error or discard status, a NaN output, a panic in
    /// the import): each answered with the last demand, flagged output-limited. 0 for others.
    #[serde(default)]
    pub fmu_errors: u64,
    /// The last of them in words (`doStep: fmi2Error at 1.25 s`).
    #[serde(default)]
    pub fmu_last_error: Option<String>,
    /// Notes on the set-up.
    pub notes: Vec<String>,
    /// Why the run failed, when it did (the counts are those until then).
    pub error: Option<String>,
}
