//! The run's summary (`summary.json`): both sides' summaries joined, and checked.
//!
//! [`RunSummary`] holds the plant's summary whole and only what the run adds to it; the
//! top-level keys that repeat the plant's headline figures (`rate_hz`, `cycles`, ...) are taken
//! from it when the file is written ([`SummaryJson`]), so no figure is copied.

use std::path::{Path, PathBuf};

use bridge::summary::{
    ControllerSummary, ForceSummary, Percentiles, PlantLatency, PlantSummary, RelayDirection, RelaySummary, VizSummary,
};
use bridge_runtime::accounting::Accounting;
use serde::Serialize;

use super::{ControllerSpec, Launch};

/// The run's summary (`summary.json`, written as [`SummaryJson`]).
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Run folder.
    pub dir: String,
    /// Namespace.
    pub namespace: String,
    /// Lock-step: whether the channels are bit-identical to the same code in one process.
    pub lockstep_identical: Option<bool>,
    /// Plant process id.
    pub plant_pid: u32,
    /// Controller process id.
    pub controller_pid: u32,
    /// The CPU the plant was pinned to (`--plant-cpu`, or lock-step's default), if any.
    pub plant_cpu: Option<usize>,
    /// The CPU our controller (or FMU runner) was pinned to, if any.
    pub controller_cpu: Option<usize>,
    /// The user's controller command, when the run drove one (`--controller-cmd`).
    pub controller_cmd: Option<String>,
    /// The FMU our runner ran as the law, when the run drove one (`--controller-fmu`).
    pub controller_fmu: Option<PathBuf>,
    /// The counts of both sides.
    pub accounting: Accounting,
    /// What viz received, when it ran.
    pub viz: Option<VizSummary>,
    /// What became of viz when it did not end cleanly (the run does not fail for it).
    pub viz_error: Option<String>,
    /// The plant's whole summary.
    pub plant: PlantSummary,
    /// The controller's whole summary (none when a user's controller wrote none).
    pub controller: Option<ControllerSummary>,
    /// A relayed run's relays (the plant's, then the controller's); empty otherwise.
    pub relays: Vec<RelaySummary>,
    /// What does not add up across the relays (part of `accounting.accounted`).
    pub relay_imbalances: Vec<String>,
    /// The spec the run ran.
    pub spec: Option<crate::spec::RunSpec>,
    /// The preflight's checks before the run (none in lock-step).
    pub preflight: Option<Vec<crate::doctor::Check>>,
    /// What `--wait auto` chose, if it was asked.
    pub wait_choice: Option<crate::spec::WaitChoice>,
}

/// `summary.json` as it is written: the run's own fields, the plant's headline figures at the
/// top level (read from [`RunSummary::plant`]), then the whole summaries.
#[derive(Debug, Serialize, schemars::JsonSchema)]
#[schemars(rename = "RunSummary")]
pub struct SummaryJson<'a> {
    /// Run folder.
    pub dir: &'a str,
    /// Namespace.
    pub namespace: &'a str,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Lock-step (waits for every command) or real time.
    pub lockstep: bool,
    /// Wait mode.
    pub wait: &'a str,
    /// Wall time of the plant's loop, s.
    pub duration_s: f64,
    /// Ticks.
    pub cycles: u64,
    /// Ticks whose command was not there in time.
    pub deadline_misses: u64,
    /// deadline_misses / cycles.
    pub miss_rate: f64,
    /// Stalls of the plant's process (it woke more than ten periods late and moved on).
    pub stalls: u64,
    /// The tick slots the stalls skipped (not in `cycles`, not in `deadline_misses`).
    pub stalled_ticks: u64,
    /// Commands that came after their deadline.
    pub late_commands: u64,
    /// Samples and commands lost in transport.
    pub lost_samples: u64,
    /// Commands the plant refused.
    pub rejected_commands: u64,
    /// Ticks in safe state.
    pub safe_state_ticks: u64,
    /// Times the loop was broken (controller silent long enough for the safe torque).
    pub outages: u64,
    /// Time the loop was broken in all, s.
    pub broken_s: f64,
    /// Lock-step: steps per second across the processes.
    pub lockstep_steps_per_s: Option<f64>,
    /// Lock-step: whether the channels are bit-identical to the same code in one process.
    pub lockstep_identical: Option<bool>,
    /// Plant process id.
    pub plant_pid: u32,
    /// Controller process id.
    pub controller_pid: u32,
    /// The CPU the plant was pinned to (`--plant-cpu`, or lock-step's default), if any.
    pub plant_cpu: Option<usize>,
    /// The CPU our controller (or FMU runner) was pinned to, if any.
    pub controller_cpu: Option<usize>,
    /// The user's controller command, when the run drove one (`--controller-cmd`).
    pub controller_cmd: Option<&'a str>,
    /// The FMU our runner ran as the law, when the run drove one (`--controller-fmu`).
    pub controller_fmu: Option<&'a Path>,
    /// The counts of both sides.
    pub accounting: &'a Accounting,
    /// Latency percentiles, ns.
    pub latency_ns: &'a PlantLatency,
    /// Controller compute time as the controller measured it, ns.
    pub controller_compute_ns: Percentiles,
    /// The transmitted force.
    pub force: Option<&'a ForceSummary>,
    /// What viz received, when it ran.
    pub viz: Option<&'a VizSummary>,
    /// What became of viz when it did not end cleanly (the run does not fail for it).
    pub viz_error: Option<&'a str>,
    /// The plant's whole summary.
    pub plant: &'a PlantSummary,
    /// The controller's whole summary (none when a user's controller wrote none: then only the
    /// plant's own counts are checked).
    pub controller: Option<&'a ControllerSummary>,
    /// A relayed run's relays (the plant's, then the controller's); empty otherwise.
    pub relays: &'a [RelaySummary],
    /// What does not add up across the relays (part of `accounting.accounted`).
    pub relay_imbalances: &'a [String],
    /// Handshakes the link lost while it came up (not an imbalance: they carry no data, and the
    /// plant repeats them until one is answered).
    pub relay_handshakes_lost: u64,
    /// The spec the run ran (`hil run`; `hil run --spec` reads it back from its TOML form).
    pub spec: Option<&'a crate::spec::RunSpec>,
    /// The cheap checks made before a real-time run (other loops alive, CPUs against the
    /// spinning processes; `hil doctor`'s `checks`), each with its status; null in lock-step.
    pub preflight: Option<&'a [crate::doctor::Check]>,
    /// `--wait auto`'s choice: the mode both processes ran in (the top-level `wait`), the CPUs
    /// the run could use, the processes that needed one, and why; null where a mode was given.
    pub wait_choice: Option<&'a crate::spec::WaitChoice>,
}

impl RunSummary {
    pub(super) fn of(
        spec: &Launch,
        p: PlantSummary,
        c: Option<ControllerSummary>,
        viz: Option<VizSummary>,
        plant_pid: u32,
        controller_pid: u32,
    ) -> Self {
        let accounting = match &c {
            Some(c) => Accounting::of(&p, c),
            None => Accounting::plant_only(&p),
        };
        Self {
            dir: spec.dir.display().to_string(),
            namespace: spec.namespace().to_string(),
            lockstep_identical: None,
            plant_pid,
            controller_pid,
            plant_cpu: spec.plant.loop_args.cpu,
            controller_cpu: spec.controller.cpu(),
            controller_cmd: match &spec.controller {
                ControllerSpec::Command(cmd) => Some(cmd.clone()),
                ControllerSpec::Ours { .. } | ControllerSpec::Fmu { .. } => None,
            },
            controller_fmu: match &spec.controller {
                ControllerSpec::Fmu { fmu, .. } => Some(fmu.clone()),
                ControllerSpec::Ours { .. } | ControllerSpec::Command(_) => None,
            },
            accounting,
            viz,
            viz_error: None,
            plant: p,
            controller: c,
            relays: Vec::new(),
            relay_imbalances: Vec::new(),
            spec: None,
            preflight: None,
            wait_choice: None,
        }
    }

    /// deadline_misses / cycles.
    pub fn miss_rate(&self) -> f64 {
        let p = &self.plant;
        if p.cycles > 0 { p.deadline_misses as f64 / p.cycles as f64 } else { 0.0 }
    }

    /// Samples and commands lost in transport.
    pub fn lost_samples(&self) -> u64 {
        self.accounting.samples_lost.saturating_add(self.plant.lost_commands)
    }

    /// The file's form, `summary.json`.
    pub fn json(&self) -> SummaryJson<'_> {
        let p = &self.plant;
        SummaryJson {
            dir: &self.dir,
            namespace: &self.namespace,
            rate_hz: p.rate_hz,
            lockstep: p.lockstep,
            wait: &p.wait,
            duration_s: p.duration_s,
            cycles: p.cycles,
            deadline_misses: p.deadline_misses,
            miss_rate: self.miss_rate(),
            stalls: p.stalls,
            stalled_ticks: p.stalled_ticks,
            late_commands: p.late_commands,
            lost_samples: self.lost_samples(),
            rejected_commands: p.rejected_commands,
            safe_state_ticks: p.safe_state_ticks,
            outages: p.outages,
            broken_s: p.broken_s,
            lockstep_steps_per_s: p.lockstep_steps_per_s,
            lockstep_identical: self.lockstep_identical,
            plant_pid: self.plant_pid,
            plant_cpu: self.plant_cpu,
            controller_cpu: self.controller_cpu,
            controller_pid: self.controller_pid,
            controller_cmd: self.controller_cmd.as_deref(),
            controller_fmu: self.controller_fmu.as_deref(),
            accounting: &self.accounting,
            latency_ns: &p.latency_ns,
            controller_compute_ns: self.controller.as_ref().map(|c| c.latency_ns.compute).unwrap_or_default(),
            force: p.force.as_ref(),
            viz: self.viz.as_ref(),
            viz_error: self.viz_error.as_deref(),
            plant: p,
            controller: self.controller.as_ref(),
            relays: &self.relays,
            relay_imbalances: &self.relay_imbalances,
            relay_handshakes_lost: handshakes_lost_on_link(&self.relays),
            spec: self.spec.as_ref(),
            preflight: self.preflight.as_deref(),
            wait_choice: self.wait_choice.as_ref(),
        }
    }
}

/// Handshakes the link lost while it came up (put on it by one relay, never taken by the other):
/// they carry no data, and the plant repeats them until one is answered, so they are reported
/// apart, not as an imbalance.
pub(super) fn handshakes_lost_on_link(relays: &[RelaySummary]) -> u64 {
    let [rp, rc] = relays else { return 0 };
    let lost =
        |put: &RelayDirection, arrived: &RelayDirection| put.handshakes_forwarded.saturating_sub(arrived.handshakes);
    lost(&rp.outbound, &rc.inbound).saturating_add(lost(&rc.outbound, &rp.inbound))
}

/// The identities across the relays of a run: each direction of each relay forwards or counts
/// what it took; the link delivers every data message put on it (handshakes apart: see
/// [`handshakes_lost_on_link`]); the plant's relay took every sample the
/// plant sent (and its end-of-run marker), the controller's every command the controller sent.
pub(super) fn relay_imbalances(s: &RunSummary) -> Vec<String> {
    relay_imbalances_of(&s.plant, s.controller.as_ref(), &s.relays)
}

/// [`relay_imbalances`] of a plant's, a controller's (where it left one) and their relays'
/// summaries.
pub fn relay_imbalances_of(
    plant: &PlantSummary,
    controller: Option<&ControllerSummary>,
    relays: &[RelaySummary],
) -> Vec<String> {
    let [rp, rc] = relays else { return vec!["a relayed run needs two relay summaries".into()] };
    let mut out = Vec::new();
    for (name, r) in [("plant's", rp), ("controller's", rc)] {
        for (way, d) in [("outbound", &r.outbound), ("inbound", &r.inbound)] {
            if !d.balanced() {
                out.push(format!("the {name} relay's {way} messages do not add up: {d:?}"));
            }
        }
    }
    let mut check = |what: &str, left: u64, right: u64| {
        if left != right {
            out.push(format!("{what}: {left} against {right}"));
        }
    };
    let data_out = |d: &RelayDirection| d.forwarded.saturating_sub(d.handshakes_forwarded);
    let data_in = |d: &RelayDirection| d.received.saturating_sub(d.handshakes);
    check("samples put on the link / arrived", data_out(&rp.outbound), data_in(&rc.inbound));
    check("commands put on the link / arrived", data_out(&rc.outbound), data_in(&rp.inbound));
    check(
        "sample handshakes arrived beyond those put on the link",
        0,
        rc.inbound.handshakes.saturating_sub(rp.outbound.handshakes_forwarded),
    );
    check(
        "command handshakes arrived beyond those put on the link",
        0,
        rp.inbound.handshakes.saturating_sub(rc.outbound.handshakes_forwarded),
    );
    let marker = u64::from(plant.cycles > 0);
    let taken = |d: &RelayDirection| (d.received.saturating_sub(d.handshakes)).saturating_add(d.gaps);
    check(
        "samples the plant sent (and its marker) / the plant's relay took",
        plant.samples_sent + marker,
        taken(&rp.outbound),
    );
    if let Some(c) = controller {
        check("commands the controller sent / the controller's relay took", c.commands_sent, taken(&rc.outbound));
    }
    out
}
