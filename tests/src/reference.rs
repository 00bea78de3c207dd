//! Plant and controller in one process, with the loop `plant run --lockstep` runs across two:
//! tick k applies the answer to sample k-1 (tick 0 the safe torque), advances one period and
//! publishes sample k. Its digest is what the cross-process run must reproduce bit for bit.

use bridge::{ChannelDigest, SensorSample};
use controller::{Controller, Mode};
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
    mut observe: impl FnMut(&SensorSample, &Controller),
) -> Controller {
    let period_ns = (1e9 / rate_hz).round() as u64;
    let dt = period_ns as f64 * 1e-9;
    let mut plant = Plant::new(params, excitation);
    let mut controller = Controller::new(mode);
    let mut demand = safe_torque_nm;
    for k in 0..ticks {
        let out = plant.step(demand, dt);
        let sample = SensorSample {
            seq: k,
            sim_time_s: out.sim_time_s,
            channels: out.channels,
            applied_torque_nm: out.applied_torque_nm,
            flags: out.flags,
            ..SensorSample::default()
        };
        demand = controller.step(&sample).torque_demand_nm;
        observe(&sample, &controller);
    }
    controller
}

/// The digest of `ticks` samples and the last sample.
pub fn lockstep_digest(
    params: &Params,
    excitation: Excitation,
    mode: Mode,
    rate_hz: f64,
    ticks: u64,
    safe_torque_nm: f64,
) -> (ChannelDigest, SensorSample) {
    let mut digest = ChannelDigest::default();
    let mut last = SensorSample::default();
    closed_loop(params, excitation, mode, rate_hz, ticks, safe_torque_nm, |s, _| {
        digest.add(s);
        last = *s;
    });
    (digest, last)
}
