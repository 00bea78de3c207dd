//! The contract between the plant (the simulated rig) and the controller (the device under test),
//! and the runtime parts every process of the bench shares.
//!
//! The contract: the `#[repr(C)]` sample types and their flags ([`sample`]), the services and the
//! ends that hold them ([`service`]), the clock ([`clock`]), the wait modes ([`pacing`]) and what
//! both sides know of the drive ([`drive`]).
//!
//! The shared runtime: sequence tracking ([`sequence`]), real-time set-up ([`rt`]), signal
//! handling ([`signal`]), latency histograms ([`latency`]), the typed summaries and the one
//! accounting check ([`summary`]), live tuning's contract ([`params`]) and an owner's side of it
//! ([`tuning`]), result files ([`files`]), the tests' scratch folders ([`scratch`]), a run's
//! recording as its readers
//! see it ([`record`]), and, behind the `cli` feature, the
//! command-line vocabulary and exit statuses of every binary (`cli`), and behind the `relay`
//! feature the Zenoh relay that carries a loop between domains or hosts (`relay`), and behind the
//! `fmu-pack` feature the packing of the FMUs the bench exports (`fmu_pack`).

#[cfg(feature = "cli")]
pub mod cli;
pub mod clock;
pub mod drive;
pub mod env;
pub mod files;
#[cfg(feature = "fmu-pack")]
pub mod fmu_pack;
pub mod latency;
pub mod pacing;
pub mod params;
pub mod record;
#[cfg(feature = "relay")]
pub mod relay;
pub mod results;
pub mod rt;
pub mod sample;
pub mod scratch;
pub mod sequence;
pub mod service;
pub mod signal;
pub mod summary;
pub mod tuning;

pub use sample::{ChannelDigest, Channels, Command, SensorSample, command_flags, sensor_flags};
pub use service::{BridgeError, ControllerEnd, Namespace, Observer, PlantEnd};
