//! The contract between the plant (the simulated rig) and the controller (the device under test).
//!
//! Everything that crosses a process boundary is defined here and only here: the `#[repr(C)]`
//! sample types and their flags ([`sample`]), the services and the ends that hold them
//! ([`service`]), and the shared machinery of a real-time loop: the clock ([`clock`]), real-time
//! set-up ([`rt`]), wait modes ([`pacing`]), signal handling ([`signal`]), latency histograms
//! ([`latency`]) and the run summaries the processes write ([`summary`]); and the baselines that
//! stress it is measured against ([`stress`]).

pub mod clock;
pub mod latency;
pub mod pacing;
pub mod rt;
pub mod sample;
pub mod service;
pub mod signal;
pub mod stress;
pub mod summary;

pub use sample::{ChannelDigest, Channels, Command, SensorSample, command_flags, sensor_flags};
pub use service::{BridgeError, ControllerEnd, Namespace, Observer, PlantEnd};
