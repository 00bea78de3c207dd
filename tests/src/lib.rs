//! The HIL test bench: what the `hil` launcher does, as a library its integration tests share.
//! `tests/` is the bench: this crate (`hil`) and, in `tests/tests/`, the integration tests of
//! every crate's processes together.
//!
//! - [`cmd`]: `hil`'s command line, one module per subcommand (its flags, its wiring).
//! - [`spec`]: [`spec::RunSpec`], one run as one typed value (`hil run`'s flags, `--spec F.toml`).
//! - [`session`]: one run of the loop's processes from a [`session::Launch`], their summaries
//!   joined.
//! - [`experiment`]: `hil experiment`, the paper's experiments through the bridge.
//! - [`stress`]: `hil stress`, the loop at several rates against same-run baselines.
//! - [`chaos`]: `hil chaos`, the loop under seeded faults with its invariants checked.
//! - [`doctor`]: `hil doctor`, whether this machine is fit for a loop at a rate.
//! - [`margin`]: `hil margin`, one injected fault swept against the controller under test.
//! - [`scenario`]: `hil test`'s scenario files, their runs and verdicts, JUnit XML.
//! - [`recording`]: a run's MCAP recording read back (`hil inspect`, `hil replay`).
//! - [`export`]: a window of a recording as CSV or Parquet (`hil inspect --csv`, `--parquet`).
//! - [`replay`]: `hil replay`, a recording played back open loop or resimulated.
//! - [`reference`]: the same plant and controller code in one process, for the lock-step check.
//! - [`launch`]: the workspace's binaries as child processes.
//! - [`terminal`]: the sweeps' progress bars.

pub mod chaos;
pub mod cmd;
pub mod doctor;
pub mod experiment;
pub mod export;
pub mod launch;
pub mod margin;
pub mod recording;
pub mod reference;
pub mod replay;
pub mod scenario;

/// A scenario, as `hil::Scenario::load(path)?.run()?.assert_passed()` spells it in a user's tests.
pub use scenario::Scenario;
pub mod session;
pub mod spec;
pub mod stress;
pub mod terminal;
