//! The Resonant EHA rig of the paper "An electro-hydrostatic actuator for hybrid active-passive
//! vibration isolation" as a model that a
//! real-time process ticks: a brushless motor driving a gear pump into a double-ended cylinder in
//! parallel with a flex plate, shaken by a test machine, with a load cell measuring the
//! transmitted force.
//!
//! - [`params`]: the parameters (Table 3 as default), loaded from TOML and validated
//!   ([`config_file`]: reading the TOML files, one error for all).
//! - [`linear`]: the linear analysis of Section 2 (eqs 1-14).
//! - [`model`]: the nonlinear model of Section 4 (eqs 15-27), integrated at a fixed step.
//! - [`excitation`]: the test machine's displacement.
//! - [`drive`]: the servo drive's torque limits.
//! - [`measure`], [`sim`]: the paper's measures of transmitted force, one operating point in
//!   process, and the search for the cancelling torque.
//! - [`realtime`]: the real-time loop that ticks the model behind the bridge (`plant run`).
//! - [`faults`]: the faults that loop injects (`plant run --faults`); [`cli`]: their flags.
//! - [`fmu`]: the rig as an FMI 3.0 co-simulation FMU (`plant export-fmu`).
//! - [`random`]: the seeded generator of the sensor noise and the injected faults.
#![doc = include_str!("../MODEL.md")]

pub mod cli;
pub mod config_file;
pub mod drive;
pub mod excitation;
pub mod faults;
pub mod fmu;
pub mod linear;
pub mod measure;
pub mod model;
pub mod params;
pub mod random;
pub mod realtime;
pub mod sim;
pub mod timeline;

pub use excitation::Excitation;
pub use model::{Output, Plant};
pub use params::{ParamError, Params};
