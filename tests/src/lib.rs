//! The HIL test bench: what the `hil` launcher does, as a library its integration tests share.
//!
//! - [`experiment`]: `hil experiment`, the paper's experiments through the bridge.
//! - [`launch`]: the workspace's binaries as child processes.
//! - [`run`]: `hil run`, plant and controller as separate processes, their summaries joined.
//! - [`reference`]: the same plant and controller code in one process, for the lock-step check.
//! - [`stress`]: `hil stress`, the loop at several rates against same-run baselines.

pub mod experiment;
pub mod launch;
pub mod reference;
pub mod run;
pub mod stress;
