//! The contract between the plant (the simulated rig) and the controller (the device under test).
//!
//! Everything that crosses a process boundary is defined here and only here: the `#[repr(C)]`
//! sample types and their flags. The other crates fill and read these types; none of them
//! defines a wire format of its own.

pub mod sample;

pub use sample::{Channels, Command, SensorSample, command_flags, sensor_flags};
