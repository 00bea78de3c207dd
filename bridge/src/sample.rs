//! `#[repr(C)]` zero-copy sample types exchanged between the plant and the controller.
//!
//! All physical quantities are SI. Times are `CLOCK_MONOTONIC` nanoseconds of the machine that
//! stamped them (only ever compared with stamps of the same machine).
//!
//! Each type is plain bytes without padding (`bytemuck::Pod`, checked at compile time): its
//! bytes are the layout of bridge/README.md, and a relay carries them as they are ([`to_bytes`],
//! [`from_bytes`]).

use iceoryx2::prelude::*;

/// The measured channels of the rig: the six recorded channels of the paper's test set-up
/// (Section 3.2) plus the drive's speed and current feedback.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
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

impl Channels {
    /// The channels' names with their units, in field order.
    pub const NAMES: [&'static str; 8] = [
        "load_cell_force_n",
        "p1_pa",
        "p2_pa",
        "resolver_angle_rad",
        "test_machine_position_m",
        "cylinder_extension_m",
        "motor_speed_rad_per_s",
        "motor_current_a",
    ];

    /// Each channel's byte offset in the struct, in the order of [`Self::NAMES`] (read from the
    /// type, for the layout tests of the Python and C mirrors).
    pub const OFFSETS: [usize; 8] = [
        std::mem::offset_of!(Channels, load_cell_force_n),
        std::mem::offset_of!(Channels, p1_pa),
        std::mem::offset_of!(Channels, p2_pa),
        std::mem::offset_of!(Channels, resolver_angle_rad),
        std::mem::offset_of!(Channels, test_machine_position_m),
        std::mem::offset_of!(Channels, cylinder_extension_m),
        std::mem::offset_of!(Channels, motor_speed_rad_per_s),
        std::mem::offset_of!(Channels, motor_current_a),
    ];

    /// The channels in field order (as [`Self::NAMES`]).
    #[inline]
    pub fn as_array(&self) -> [f64; 8] {
        [
            self.load_cell_force_n,
            self.p1_pa,
            self.p2_pa,
            self.resolver_angle_rad,
            self.test_machine_position_m,
            self.cylinder_extension_m,
            self.motor_speed_rad_per_s,
            self.motor_current_a,
        ]
    }

    /// The channels from an array in field order (as [`Self::NAMES`]).
    #[inline]
    pub fn from_array(v: [f64; 8]) -> Self {
        Self {
            load_cell_force_n: v[0],
            p1_pa: v[1],
            p2_pa: v[2],
            resolver_angle_rad: v[3],
            test_machine_position_m: v[4],
            cylinder_extension_m: v[5],
            motor_speed_rad_per_s: v[6],
            motor_current_a: v[7],
        }
    }
}

impl SensorSample {
    /// Its iceoryx2 type name (the `#[type_name]` above; a test checks they agree).
    pub const TYPE_NAME: &'static str = "resonant_eha::SensorSample::v1";
}

impl Command {
    /// Its iceoryx2 type name (the `#[type_name]` above; a test checks they agree).
    pub const TYPE_NAME: &'static str = "resonant_eha::Command::v1";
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
    /// A command was rejected (non-finite, out of range, answering a sample never sent, an
    /// unknown flag bit, the handshake bit outside a handshake answer, a non-zero `reserved`) or
    /// repeated the last one's number, and was not applied.
    pub const COMMAND_REJECTED: u32 = 1 << 7;
    /// The plant has ended its run: this sample carries no measurement and wants no answer.
    pub const END_OF_RUN: u32 = 1 << 8;
    /// The plant waits for a controller before starting its clock: answer with a command that
    /// carries [`super::command_flags::HANDSHAKE`]. Not a measurement.
    pub const HANDSHAKE: u32 = 1 << 9;
    /// The model left its envelope in this tick: a line pressure beyond the pressure sensors'
    /// range or a force beyond the load cell's (the reading saturates there), or a state that
    /// is no longer finite. What the
    /// samples say from here on is not the rig's.
    pub const OUT_OF_ENVELOPE: u32 = 1 << 10;
    /// The plant's process stalled before this tick (it was stopped, or not run, for longer
    /// than a few periods): the skipped ticks were not replayed; the schedule resumed at the
    /// current time and the model at the state it had (the simulated world held still with it).
    pub const STALLED: u32 = 1 << 11;
    /// Set by a replay (`hil replay`), never by a plant: the controller met this sample behind a
    /// newer one in the recorded run (a backlog) and skipped it; the newer one follows at once.
    /// A runner that answers the newest sample holds this one until the next comes, and never
    /// answers it.
    pub const BACKLOG: u32 = 1 << 12;
    /// Every bit above; a sample with another one is from a plant this build does not know,
    /// and is refused.
    pub const KNOWN: u32 = (1 << 13) - 1;
}

/// Status flags carried by [`Command::flags`].
pub mod command_flags {
    /// The controller saw a non-finite or out-of-range sensor sample and held its last output.
    pub const INPUT_REJECTED: u32 = 1 << 0;
    /// The controller limited its output (drive limits or slew).
    pub const OUTPUT_LIMITED: u32 = 1 << 1;
    /// The answer to a handshake sample: no torque, no place in the command sequence.
    pub const HANDSHAKE: u32 = 1 << 2;
    /// Every bit above; a command with another one is refused where it is checked (the relay).
    pub const KNOWN: u32 = (1 << 3) - 1;
}

/// One plant tick, plant -> controller.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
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
    /// Round trip of the command applied in this tick (from the scheduled time of the sample it
    /// answered to its arrival), ns, saturating; 0 when no command was applied (miss, safe
    /// state). Lets observers plot the loop's latency without a clock of their own.
    pub round_trip_ns: u32,
}

/// The controller's answer to one sensor sample, controller -> plant.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
#[type_name("resonant_eha::Command::v1")]
pub struct Command {
    /// The [`SensorSample::seq`] this command answers.
    pub answers_seq: u64,
    /// Command number, from 0, without gaps on the sender's side (so the plant can count losses).
    pub seq: u64,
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

/// The bytes of a sample, as they are in shared memory.
pub fn to_bytes<T: bytemuck::Pod>(sample: &T) -> &[u8] {
    bytemuck::bytes_of(sample)
}

/// A sample from its bytes; `None` unless there are exactly as many as the type has.
pub fn from_bytes<T: bytemuck::Pod>(bytes: &[u8]) -> Option<T> {
    bytemuck::try_pod_read_unaligned(bytes).ok()
}

/// A running digest of the recorded channels of a sequence of samples (their bit patterns, with
/// the simulated time and the applied torque; not the status flags): two runs are bit-identical
/// when their digests are equal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelDigest(pub u64);

impl Default for ChannelDigest {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl ChannelDigest {
    /// Folds one sample in.
    #[inline]
    pub fn add(&mut self, s: &SensorSample) {
        let words = [s.seq, s.sim_time_s.to_bits(), s.applied_torque_nm.to_bits()];
        for word in words.into_iter().chain(s.channels.as_array().map(f64::to_bits)) {
            self.0 = (self.0 ^ word).wrapping_mul(0x0000_0100_0000_01b3).rotate_left(29);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::mem::{align_of, offset_of, size_of};

    use super::*;

    /// The byte layout documented in bridge/README.md for C, C++ and Python clients.
    #[test]
    fn layout_is_the_documented_one() {
        assert_eq!((size_of::<SensorSample>(), align_of::<SensorSample>()), (112, 8));
        assert_eq!(offset_of!(SensorSample, seq), 0);
        assert_eq!(offset_of!(SensorSample, tick_time_ns), 8);
        assert_eq!(offset_of!(SensorSample, send_time_ns), 16);
        assert_eq!(offset_of!(SensorSample, sim_time_s), 24);
        assert_eq!(offset_of!(SensorSample, channels), 32);
        assert_eq!(offset_of!(SensorSample, applied_torque_nm), 96);
        assert_eq!(offset_of!(SensorSample, flags), 104);
        assert_eq!(offset_of!(SensorSample, round_trip_ns), 108);
        assert_eq!(size_of::<Channels>(), 64);
        assert_eq!(Channels::OFFSETS, [0, 8, 16, 24, 32, 40, 48, 56]);
        assert_eq!((size_of::<Command>(), align_of::<Command>()), (48, 8));
        assert_eq!(offset_of!(Command, answers_seq), 0);
        assert_eq!(offset_of!(Command, seq), 8);
        assert_eq!(offset_of!(Command, torque_demand_nm), 16);
        assert_eq!(offset_of!(Command, receive_time_ns), 24);
        assert_eq!(offset_of!(Command, send_time_ns), 32);
        assert_eq!(offset_of!(Command, flags), 40);
        assert_eq!(offset_of!(Command, reserved), 44);
    }

    #[test]
    fn digest_sees_every_bit() {
        let a = SensorSample::default();
        let mut b = a;
        b.channels.p1_pa = f64::from_bits(1);
        let (mut da, mut db) = (ChannelDigest::default(), ChannelDigest::default());
        da.add(&a);
        db.add(&b);
        assert_ne!(da, db);
        let mut dc = ChannelDigest::default();
        dc.add(&SensorSample { flags: 7, ..a });
        assert_eq!(da, dc, "flags are status, not channels");
    }

    #[test]
    fn type_names_carry_the_layout_version() {
        use iceoryx2::prelude::ZeroCopySend;
        // SAFETY: type_name only returns the static name given in #[type_name].
        assert_eq!(unsafe { SensorSample::type_name() }, "resonant_eha::SensorSample::v1");
        assert_eq!(unsafe { Command::type_name() }, "resonant_eha::Command::v1");
        // SAFETY: as above.
        assert_eq!(unsafe { SensorSample::type_name() }, SensorSample::TYPE_NAME);
        // SAFETY: as above.
        assert_eq!(unsafe { Command::type_name() }, Command::TYPE_NAME);
    }

    #[test]
    fn bytes_round_trip_and_a_wrong_length_is_refused() {
        let s = SensorSample { seq: 7, sim_time_s: 0.25, flags: sensor_flags::STALLED, ..SensorSample::default() };
        let bytes = to_bytes(&s);
        assert_eq!(bytes.len(), 112);
        assert_eq!(bytes[..8], 7u64.to_ne_bytes());
        assert_eq!(from_bytes::<SensorSample>(bytes), Some(s));
        assert_eq!(from_bytes::<SensorSample>(&bytes[1..]), None);
        assert_eq!(from_bytes::<Command>(bytes), None);
        let c = Command { seq: 3, torque_demand_nm: -1.5, ..Command::default() };
        assert_eq!(from_bytes::<Command>(to_bytes(&c)), Some(c));
    }
}
