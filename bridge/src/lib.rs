//! The contract between the plant (the simulated rig) and the controller (the device under test):
//! what a client in any language needs to join a loop, and nothing else.
//!
//! The `#[repr(C)]` sample types and their flags ([`sample`]), the services, their settings and
//! the ends that hold them ([`service`]), live tuning's requests and replies ([`params`]), the
//! summaries every process writes ([`summary`]), the environment variables the bench passes
//! ([`env`]), the clock every stamp uses ([`clock`]), the wait modes ([`pacing`]), how a process
//! is asked to stop ([`signal`]) and what both sides know of the drive ([`drive`]).
//!
//! The machinery the bench's own processes share (the relay and its TLS, live tuning's owner
//! side, latency histograms, sequence tracking, real-time set-up, the command-line vocabulary,
//! result files, recordings, FMU packing) is `bridge-runtime` (`bridge/runtime`), which depends
//! on this crate, never the reverse.

pub mod clock;
pub mod drive;
pub mod env;
pub mod pacing;
pub mod params;
pub mod sample;
pub mod service;
pub mod signal;
pub mod summary;

pub use sample::{ChannelDigest, Channels, Command, SensorSample, command_flags, sensor_flags};
pub use service::{BridgeError, ControllerEnd, Namespace, Observer, PlantEnd};
