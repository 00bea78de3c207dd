//! Live viewing of the rig in Rerun, as an extra subscriber of the bridge that nobody waits for,
//! and recordings of runs and experiments.
//!
//! - [`live`]: the live view (decimated, or every sample), its counts.
//! - [`layout`]: entity paths and blueprints.
//! - [`sink`]: spawn, connect, serve the web viewer, or save `.rrd`.
//! - [`experiment`]: the experiments' sweeps and the Bode plots as a recording.
//! - [`periods`]: a run's period log as a recording (a failing check's evidence).
//!
//! Only this crate depends on rerun.

pub mod experiment;
pub mod layout;
pub mod live;
pub mod periods;
pub mod sink;
