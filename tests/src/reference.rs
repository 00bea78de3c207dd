//! Plant and controller in one process, with the loop `plant run --lockstep` runs across two:
//! tick k applies the answer to sample k-1 (tick 0 the safe torque), advances one period and
//! publishes sample k. Its digest is what the cross-process run must reproduce bit for bit, with
//! the same injected faults if the run had any: a sample an input stall withholds is not seen
//! by the controller, its tick misses its answer, and the drive holds as the plant's does (the
//! same [`DriveHold`], safe state included).

use bridge::sample::sensor_flags;
use bridge::{ChannelDigest, SensorSample};
use bridge_runtime::latency::LatencyHistogram;
use controller::{Controller, Mode};
use plant::faults::{Faults, Missing};
use plant::realtime::SafeTorque;
use plant::realtime::hold::{DEFAULT_SAFE_AFTER_MISSES, DriveHold};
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
    let safe_torque = SafeTorque::Fixed(safe_torque_nm);
    let spec = LoopSpec { excitation, mode, rate_hz, ticks, safe_torque, faults: None };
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
    /// The torque of tick 0 and of an outage (`plant run`'s default: hold the mean).
    pub safe_torque: SafeTorque,
    /// Faults the plant injects (sensor and command paths, input stalls).
    pub faults: Option<Faults>,
}

/// The loop with a sensor path that `corrupt` may change before the controller sees a sample
/// (the controller drives the plant with what it makes of the changed samples); `observe` sees
/// every sample sent (not those an input stall withheld) and the controller after it answered.
/// Returns the controller.
pub fn closed_loop_through(
    params: &Params,
    spec: LoopSpec,
    mut corrupt: impl FnMut(&mut SensorSample),
    mut observe: impl FnMut(&SensorSample, &Controller),
) -> Controller {
    let LoopSpec { excitation, mode, rate_hz, ticks, safe_torque, mut faults } = spec;
    let period_ns = (1e9 / rate_hz).round() as u64;
    let dt = period_ns as f64 * 1e-9;
    let mut plant = Plant::new(params, excitation);
    let mut controller = Controller::new(mode);
    let mut delays = LatencyHistogram::new();
    let mut hold = DriveHold::new(dt, safe_torque, DEFAULT_SAFE_AFTER_MISSES);
    // The answer to the last sample (none to a withheld one).
    let mut answer: Option<bridge::Command> = None;
    for k in 0..ticks {
        let due = k > 0;
        // The flags the plant adds: as the controller process sees them.
        let mut flags = 0;
        if due {
            match answer {
                Some(_) => hold.answered(),
                None => {
                    hold.missed();
                    flags |= sensor_flags::COMMAND_MISSING;
                }
            }
            let (delivered, missing) = match &mut faults {
                Some(f) => {
                    let arriving = answer.take();
                    let path = f.command_path();
                    (path.map_or(arriving, |p| p.pass(k, arriving, plant.time_s(), &mut delays)), f.missing())
                }
                None => (answer.take(), Missing::Hold),
            };
            hold.deliver(delivered.map(|c| c.torque_demand_nm), missing);
        }
        let (demand_nm, safe) = hold.demand(due);
        if safe {
            flags |= sensor_flags::SAFE_STATE;
        }
        let out = plant.step(demand_nm, dt);
        let (channels, withheld) = match &mut faults {
            Some(f) => (f.sensors(&out.channels, out.sim_time_s), f.withhold(out.sim_time_s)),
            None => (out.channels, false),
        };
        if withheld {
            continue;
        }
        let sample = SensorSample {
            seq: k,
            sim_time_s: out.sim_time_s,
            channels,
            applied_torque_nm: out.applied_torque_nm,
            flags: flags | out.flags,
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
