//! The contract between the plant (the simulated rig) and the controller (the device under test),
//! and the runtime parts every process of the bench shares.
//!
//! The contract: the `#[repr(C)]` sample types and their flags ([`sample`]), the services and the
//! ends that hold them ([`service`]), the clock ([`clock`]), the wait modes ([`pacing`]) and what
//! both sides know of the drive ([`drive`]).
//!
//! The shared runtime: sequence tracking ([`sequence`]), real-time set-up ([`rt`]), signal
//! handling ([`signal`]), latency histograms ([`latency`]), the typed summaries and the one
//! accounting check ([`summary`]), live tuning's contract ([`params`]), result files
//! ([`files`]), the tests' scratch folders ([`scratch`]), and, behind the `cli` feature, the
//! command-line vocabulary and exit statuses of every binary (`cli`), and behind the `relay`
//! feature the Zenoh relay that carries a loop between domains or hosts (`relay`). The rest of
//! the runtime (live tuning's owner side, recordings, result files, FMU packing) is in
//! `bridge-runtime` (`bridge/runtime`), which depends on this crate.

#[cfg(feature = "cli")]
pub mod cli;
pub mod clock;
pub mod drive;
pub mod env;
pub mod files;
pub mod latency;
pub mod pacing;
pub mod params;
#[cfg(feature = "relay")]
pub mod relay;
pub mod rt;
pub mod sample;
pub mod scratch;
pub mod sequence;
pub mod service;
pub mod signal;
pub mod summary;

pub use sample::{ChannelDigest, Channels, Command, SensorSample, command_flags, sensor_flags};
pub use service::{BridgeError, ControllerEnd, Namespace, Observer, PlantEnd};
