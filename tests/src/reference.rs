//! Plant and controller in one process, with the loop `plant run --lockstep` runs across two:
//! tick k applies the answer to sample k-1 (tick 0 the safe torque), advances one period and
//! publishes sample k. Its digest is what the cross-process run must reproduce bit for bit, with
//! the same injected faults if the run had any (but no input stall: the plant's safe state is
//! not modelled here).

use bridge::latency::LatencyHistogram;
use bridge::{ChannelDigest, SensorSample};
use controller::{Controller, Mode};
use plant::faults::{Faults, Missing};
use plant::{Excitation, Params, Plant};

/// Runs `ticks` ticks of the loop; `observe` sees every sample and the controller after it
/// answered. Returns the controller.
pub fn closed_loop(
    params: &Params,
    excitation: Excitation,
    mode: Mode,
    rate_hz: f64,
    ticks: u64,
    safe_torque_nm: f64,
    observe: impl FnMut(&SensorSample, &Controller),
) -> Controller {
    let spec = LoopSpec { excitation, mode, rate_hz, ticks, safe_torque_nm, faults: None };
    closed_loop_through(params, spec, |_| {}, observe)
}

/// What [`closed_loop_through`] runs.
pub struct LoopSpec {
    /// The test machine's displacement.
    pub excitation: Excitation,
    /// The controller's mode.
    pub mode: Mode,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Ticks to run.
    pub ticks: u64,
    /// The torque of tick 0, N·m.
    pub safe_torque_nm: f64,
    /// Faults the plant injects (sensor and command paths).
    pub faults: Option<Faults>,
}

/// The loop with a sensor path that `corrupt` may change before the controller sees a sample
/// (the controller drives the plant with what it makes of the changed samples); `observe` sees
/// every sample as sent and the controller after it answered. Returns the controller.
pub fn closed_loop_through(
    params: &Params,
    spec: LoopSpec,
    mut corrupt: impl FnMut(&mut SensorSample),
    mut observe: impl FnMut(&SensorSample, &Controller),
) -> Controller {
    let LoopSpec { excitation, mode, rate_hz, ticks, safe_torque_nm, mut faults } = spec;
    let period_ns = (1e9 / rate_hz).round() as u64;
    let dt = period_ns as f64 * 1e-9;
    let mut plant = Plant::new(params, excitation);
    let mut controller = Controller::new(mode);
    let mut delays = LatencyHistogram::new();
    // What the drive holds (the plant's starts at 0 N·m), and the last answer.
    let (mut held, mut answer): (f64, Option<bridge::Command>) = (0.0, None);
    for k in 0..ticks {
        let demand = match (&mut faults, answer) {
            (_, None) => safe_torque_nm,
            (None, Some(c)) => c.torque_demand_nm,
            (Some(f), arriving) => {
                match f.command(k, arriving, plant.time_s(), &mut delays) {
                    Some(c) => held = c.torque_demand_nm,
                    None if f.missing() == Missing::Zero => held = 0.0,
                    None => {}
                }
                held
            }
        };
        let out = plant.step(demand, dt);
        let channels = faults.as_mut().map_or(out.channels, |f| f.sensors(&out.channels, out.sim_time_s));
        let sample = SensorSample {
            seq: k,
            sim_time_s: out.sim_time_s,
            channels,
            applied_torque_nm: out.applied_torque_nm,
            flags: out.flags,
            ..SensorSample::default()
        };
        let mut seen = sample;
        corrupt(&mut seen);
        // Numbered as the runner numbers them: one per sample answered.
        answer = Some(bridge::Command { seq: k, ..controller.step(&seen) });
        observe(&sample, &controller);
    }
    controller
}

/// The digest of `ticks` samples and the last sample.
pub fn lockstep_digest(params: &Params, spec: LoopSpec) -> (ChannelDigest, SensorSample) {
    let mut digest = ChannelDigest::default();
    let mut last = SensorSample::default();
    closed_loop_through(
        params,
        spec,
        |_| {},
        |s, _| {
            digest.add(s);
            last = *s;
        },
    );
    (digest, last)
}
