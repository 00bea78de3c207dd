//! A run's recording (`--record F.mcap`) as every reader of it sees it: the channels' topics,
//! the schemas that let a reader decode the messages without our code, the messages' bytes, and
//! the loop's events. The plant writes it, `hil inspect` and `hil replay` read it.
//!
//! The samples and commands are `ros2msg` schemas with CDR encoding: a CDR body aligns each
//! primitive to its size from the start of the body (after a 4-byte header, `00 01 00 00`:
//! little-endian), and both types are naturally aligned with no padding (`bytemuck::Pod`), so
//! their bytes as they are in memory are their CDR body unchanged.

use serde::{Deserialize, Serialize};

use bridge::sample::{Command, SensorSample, from_bytes, to_bytes};

// The CDR bodies below are the types' in-memory bytes: little-endian machines only.
#[cfg(not(target_endian = "little"))]
compile_error!("the recording's CDR bodies are the samples' little-endian bytes");

/// The recording's channels, named for the services they carry: `<namespace>/<suffix>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    /// Every sample the plant sent.
    Sensor,
    /// Every command the plant received, as it came.
    Command,
    /// The loop's events ([`LoopEvent`], JSON).
    Events,
}

impl Topic {
    /// All, in the order a recording adds them.
    pub const ALL: [Topic; 3] = [Topic::Sensor, Topic::Command, Topic::Events];

    /// The topic in namespace `ns`.
    pub fn name(self, ns: &str) -> String {
        format!("{ns}/{}", self.suffix())
    }

    /// The part after the namespace.
    pub fn suffix(self) -> &'static str {
        match self {
            Topic::Sensor => "sensor",
            Topic::Command => "command",
            Topic::Events => "events",
        }
    }

    /// The schema's name, encoding and text, and the messages' encoding.
    pub fn schema(self) -> (&'static str, &'static str, String, &'static str) {
        match self {
            Topic::Sensor => ("resonant_eha/msg/SensorSample", "ros2msg", SENSOR_SCHEMA.to_string(), "cdr"),
            Topic::Command => ("resonant_eha/msg/Command", "ros2msg", COMMAND_SCHEMA.to_string(), "cdr"),
            Topic::Events => {
                let schema = serde_json::to_string(&schemars::schema_for!(LoopEvent)).unwrap_or_default();
                ("resonant_eha/LoopEvent", "jsonschema", schema, "json")
            }
        }
    }
}

/// The sample's `ros2msg` definition: its fields in order, the channels a nested message.
pub const SENSOR_SCHEMA: &str = "\
uint64 seq
uint64 tick_time_ns
uint64 send_time_ns
float64 sim_time_s
resonant_eha/Channels channels
float64 applied_torque_nm
uint32 flags
uint32 round_trip_ns
================================================================================
MSG: resonant_eha/Channels
float64 load_cell_force_n
float64 p1_pa
float64 p2_pa
float64 resolver_angle_rad
float64 test_machine_position_m
float64 cylinder_extension_m
float64 motor_speed_rad_per_s
float64 motor_current_a
";

/// The command's `ros2msg` definition.
pub const COMMAND_SCHEMA: &str = "\
uint64 answers_seq
uint64 seq
float64 torque_demand_nm
uint64 receive_time_ns
uint64 send_time_ns
uint32 flags
uint32 reserved
";

/// The CDR encapsulation header: plain CDR, little-endian, no options.
pub const CDR_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A sample's CDR message: the header, then its bytes.
pub fn sensor_cdr(s: &SensorSample) -> [u8; 4 + std::mem::size_of::<SensorSample>()] {
    cdr(to_bytes(s))
}

/// A command's CDR message.
pub fn command_cdr(c: &Command) -> [u8; 4 + std::mem::size_of::<Command>()] {
    cdr(to_bytes(c))
}

fn cdr<const N: usize>(body: &[u8]) -> [u8; N] {
    let mut out = [0u8; N];
    out[..4].copy_from_slice(&CDR_HEADER);
    out[4..].copy_from_slice(body);
    out
}

/// A sample from its CDR message; `None` for a wrong header or length.
pub fn sensor_from_cdr(message: &[u8]) -> Option<SensorSample> {
    from_bytes(message.strip_prefix(&CDR_HEADER)?)
}

/// A command from its CDR message.
pub fn command_from_cdr(message: &[u8]) -> Option<Command> {
    from_bytes(message.strip_prefix(&CDR_HEADER)?)
}

/// What happened in the loop, on the `events` channel, stamped with the tick it happened at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct LoopEvent {
    /// The tick.
    pub tick: u64,
    /// Its simulated time, s.
    pub sim_time_s: f64,
    /// What.
    #[serde(flatten)]
    pub kind: EventKind,
}

/// The kinds of [`LoopEvent`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum EventKind {
    /// The first tick.
    RunStarted,
    /// The plant began holding its safe torque (the controller absent or silent).
    SafeStateEntered,
    /// An answer came: the plant applies commands again.
    SafeStateLeft,
    /// The plant's process woke far past a tick: these tick slots were skipped.
    Stall {
        /// Slots skipped.
        skipped: u64,
    },
    /// An injected input stall began: from this tick no sample reaches the controller.
    InputStallStarted,
    /// The input stall ended: this tick's sample is the first the controller sees again.
    InputStallEnded,
    /// The controller's process is gone (dead, or cleaned away): found by the plant's watchdog
    /// while the controller was silent, within a fraction of a second of its death. A new
    /// controller's first answer is the next `safe_state_left`.
    ControllerGone,
    /// A timeline change took effect.
    TimelineChange {
        /// Its place in the timeline file, from 1.
        change: u64,
    },
    /// A command was refused (its `seq`).
    CommandRejected {
        /// The command's number.
        seq: u64,
    },
    /// A command repeated the last one's number.
    CommandDuplicate {
        /// The command's number.
        seq: u64,
    },
    /// A command came after its deadline.
    CommandLate {
        /// The command's number.
        seq: u64,
    },
    /// An injected fault dropped a command that came on time (its `seq`).
    CommandDropped {
        /// The command's number.
        seq: u64,
    },
    /// `--record-windows-s`: from this tick, samples and commands are not recorded.
    RecordingPaused,
    /// From this tick they are recorded again.
    RecordingResumed,
    /// A fault file's section came into its window (`start_s`): `command`, or
    /// `sensors.<channel>`.
    FaultStarted {
        /// The section.
        fault: String,
    },
    /// The section's window closed (`stop_s`).
    FaultEnded {
        /// The section.
        fault: String,
    },
    /// A live change of a parameter (`hil tune set`) took effect at this tick, as its owner
    /// announced it on `<ns>/parameter_changes`.
    ParameterChanged {
        /// The parameter.
        name: String,
        /// Its new value.
        value: f64,
        /// Its value before (null: the owner did not say it).
        previous: Option<f64>,
        /// Whose: `controller` or `plant` (absent: the announcement did not say).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        owner: Option<String>,
    },
    /// The last tick was done.
    RunEnded,
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn a_sample_and_a_command_come_back_from_their_cdr_messages_and_a_bad_one_does_not() {
        let s = SensorSample { seq: 7, sim_time_s: 0.1 + 0.2, flags: 3, round_trip_ns: 9, ..SensorSample::default() };
        let m = sensor_cdr(&s);
        assert_eq!((m.len(), &m[..4]), (116, &CDR_HEADER[..]));
        assert_eq!(sensor_from_cdr(&m), Some(s));
        let c = Command { answers_seq: 6, seq: 5, torque_demand_nm: -1.5, flags: 2, ..Command::default() };
        assert_eq!(command_from_cdr(&command_cdr(&c)), Some(c));
        assert_eq!(sensor_from_cdr(&m[..115]), None);
        let mut big_endian = m;
        big_endian[1] = 0;
        assert_eq!(sensor_from_cdr(&big_endian), None);
        let e = LoopEvent { tick: 3, sim_time_s: 3e-4, kind: EventKind::Stall { skipped: 12 } };
        let json = serde_json::to_string(&e).unwrap();
        assert_eq!(json, r#"{"tick":3,"sim_time_s":0.0003,"event":"stall","skipped":12}"#);
        assert_eq!(serde_json::from_str::<LoopEvent>(&json).unwrap(), e);
    }
}
