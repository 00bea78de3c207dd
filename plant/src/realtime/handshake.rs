//! The run's start: handshake samples until a controller answers one, so that both directions
//! are connected and the controller misses no sample of the run.

use bridge::clock;
use bridge::sample::{SensorSample, command_flags, sensor_flags};
use bridge::{BridgeError, PlantEnd};

use super::{RunConfig, RunError};

/// What the plant prints (after `plant: `) once a controller answered its handshake: the run
/// began (`hil` watches the plant's log for it, to tell a peer gone before the run from one
/// gone in it).
pub const RUN_BEGAN: &str = "a controller answered in namespace";

/// Sends handshake samples until a controller answers one, calling `look` (the parameter
/// service's) between them: `false` if a signal came first.
pub(super) fn wait_for_controller(end: &PlantEnd, cfg: &RunConfig, look: &mut dyn FnMut()) -> Result<bool, RunError> {
    let waiting_since = clock::now_ns();
    let mut told = false;
    let hello = SensorSample { flags: sensor_flags::HANDSHAKE, ..SensorSample::default() };
    loop {
        if bridge::signal::termination_requested() {
            return Ok(false);
        }
        if let Some(limit) = cfg.start_timeout_s
            && (clock::now_ns() - waiting_since) as f64 * 1e-9 > limit
        {
            return Err(RunError::NoController { namespace: cfg.namespace.to_string(), seconds: limit });
        }
        if !told && !end.controller_present() {
            println!("plant: waiting for a controller in namespace {}", cfg.namespace);
            told = true;
        }
        look();
        end.publish(&SensorSample { send_time_ns: clock::now_ns(), ..hello })?;
        if handshake_answered(end)? {
            println!("plant: {RUN_BEGAN} {}: running", cfg.namespace);
            return Ok(true);
        }
    }
}

/// Watches the commands for 1 ms for an answer to a handshake sample.
fn handshake_answered(end: &PlantEnd) -> Result<bool, BridgeError> {
    let until = clock::now_ns() + 1_000_000;
    while clock::now_ns() < until {
        while let Some(c) = end.receive_command()? {
            if c.flags & command_flags::HANDSHAKE != 0 {
                return Ok(true);
            }
        }
        clock::sleep_until_ns(clock::now_ns() + 50_000);
    }
    Ok(false)
}
