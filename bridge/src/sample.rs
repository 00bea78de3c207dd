//! `#[repr(C)]` zero-copy sample types exchanged between the plant and the controller.
//!
//! All physical quantities are SI. Times are `CLOCK_MONOTONIC` nanoseconds of the machine that
//! stamped them (only ever compared with stamps of the same machine).

use iceoryx2::prelude::*;

/// The measured channels of the rig: the six recorded channels of the paper's test set-up
/// (Section 3.2) plus the drive's speed and current feedback.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("resonant_eha::Channels::v1")]
pub struct Channels {
    /// Load cell force = net transmitted force F_Ne of eq 27, N (positive in compression of the
    /// flex plate, i.e. the sign of k·x).
    pub load_cell_force_n: f64,
    /// Pressure in line 1 (positive pressure extends the rod), absolute, Pa.
    pub p1_pa: f64,
    /// Pressure in line 2 (positive pressure retracts the rod), absolute, Pa.
    pub p2_pa: f64,
    /// Resolver angle of the motor rotor within one revolution, rad, in [0, 2π).
    pub resolver_angle_rad: f64,
    /// Test machine displacement (its LVDT), m.
    pub test_machine_position_m: f64,
    /// Cylinder extension (the LVDT between flex plate and cylinder), m.
    pub cylinder_extension_m: f64,
    /// Motor speed (drive velocity feedback), rad/s.
    pub motor_speed_rad_per_s: f64,
    /// Motor current (drive current feedback), A.
    pub motor_current_a: f64,
}

/// Status flags carried by [`SensorSample::flags`].
pub mod sensor_flags {
    /// The command for this tick had not arrived in time: the last command was held.
    pub const COMMAND_MISSING: u32 = 1 << 0;
    /// A command arrived after its deadline (counted, never applied).
    pub const COMMAND_LATE: u32 = 1 << 1;
    /// The plant holds its safe torque because the controller is absent or silent.
    pub const SAFE_STATE: u32 = 1 << 2;
    /// The drive clipped the demand at its peak torque.
    pub const PEAK_LIMIT: u32 = 1 << 3;
    /// The drive folded the demand back to its continuous (thermal) rating.
    pub const CONTINUOUS_LIMIT: u32 = 1 << 4;
    /// A cross-line relief valve was open during this tick.
    pub const RELIEF_OPEN: u32 = 1 << 5;
    /// A line pressure sat on its floor (cavitation) during this tick.
    pub const PRESSURE_FLOOR: u32 = 1 << 6;
    /// A command was rejected (non-finite or out of range) and not applied.
    pub const COMMAND_REJECTED: u32 = 1 << 7;
}

/// Status flags carried by [`Command::flags`].
pub mod command_flags {
    /// The controller saw a non-finite or out-of-range sensor sample and held its last output.
    pub const INPUT_REJECTED: u32 = 1 << 0;
    /// The controller limited its output (drive limits or slew).
    pub const OUTPUT_LIMITED: u32 = 1 << 1;
}

/// One plant tick, plant -> controller.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("resonant_eha::SensorSample::v1")]
pub struct SensorSample {
    /// Tick number, from 0, without gaps on the sender's side.
    pub seq: u64,
    /// When this tick was scheduled, CLOCK_MONOTONIC ns.
    pub tick_time_ns: u64,
    /// When the sample was handed to the transport, CLOCK_MONOTONIC ns.
    pub send_time_ns: u64,
    /// Simulated time at the end of the tick, s.
    pub sim_time_s: f64,
    /// The measured channels.
    pub channels: Channels,
    /// Torque the drive applied during the tick (after its limits), N·m.
    pub applied_torque_nm: f64,
    /// [`sensor_flags`] bits.
    pub flags: u32,
    /// Explicit padding, always zero.
    pub reserved: u32,
}

/// The controller's answer to one sensor sample, controller -> plant.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("resonant_eha::Command::v1")]
pub struct Command {
    /// The [`SensorSample::seq`] this command answers.
    pub answers_seq: u64,
    /// Torque demand to the drive, N·m.
    pub torque_demand_nm: f64,
    /// When the controller received the sensor sample, CLOCK_MONOTONIC ns.
    pub receive_time_ns: u64,
    /// When the controller handed this command to the transport, CLOCK_MONOTONIC ns.
    pub send_time_ns: u64,
    /// [`command_flags`] bits.
    pub flags: u32,
    /// Explicit padding, always zero.
    pub reserved: u32,
}
