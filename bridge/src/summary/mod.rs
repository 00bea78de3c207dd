//! What the processes write at the end of a run, one definition for the writer and every reader
//! (`hil`, the tests, scripts): the plant's, the controller's and viz's summaries (JSON), the
//! excitation periods the plant records (`periods.csv`), and the one check that the two sides'
//! counts add up ([`Accounting`]).
//!
//! Each file holds one: [`PlantSummary`] with its latencies, force and fault counts (`plant`),
//! [`ControllerSummary`] (`controller`), [`VizSummary`] (`viz`), [`RelaySummary`] (`relay`),
//! [`Accounting`] with the identities and what fails (`accounting`), [`PeriodRecord`] and
//! `periods.csv` (`periods`).

mod accounting;
mod controller;
mod periods;
mod plant;
mod relay;
mod viz;

pub use accounting::{Accounting, Imbalance};
pub use controller::{ControllerLatency, ControllerSummary};
pub use periods::PeriodRecord;
pub use plant::{
    CommandFaultCounts, FaultSummary, ForceSummary, NetForce, PlantLatency, PlantSummary, RecordingSummary,
    SensorFaultCounts, TimelineChange,
};
pub use relay::{RelayDirection, RelaySummary};
pub use viz::VizSummary;

/// An error and its causes on one line (`a: b: c`), for a summary's `error` field.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}
