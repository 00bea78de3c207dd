//! What the processes write at the end of a run, one definition for the writer and every reader
//! (`hil`, the tests, scripts): the plant's, the controller's, viz's and a relay's summaries
//! (JSON). The check that the two sides' counts add up and the excitation periods the plant
//! records (`periods.csv`) are the runtime's (`bridge_runtime::accounting`, `::periods`).
//!
//! Each file holds one: [`PlantSummary`] with its latencies, force and fault counts (`plant`),
//! [`ControllerSummary`] (`controller`), [`VizSummary`] (`viz`), [`RelaySummary`] (`relay`);
//! every latency figure is a set of [`Percentiles`].

use serde::{Deserialize, Serialize};

mod controller;
mod plant;
mod relay;
mod viz;

pub use controller::{ControllerLatency, ControllerSummary};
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

/// The sum of counts, in u128 so that no peer's numbers can overflow it.
pub fn sum_counts(counts: &[u64]) -> u128 {
    counts.iter().map(|&x| u128::from(x)).sum()
}

/// Percentiles of a histogram, ns.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[allow(missing_docs)] // the names are the percentiles
pub struct Percentiles {
    pub count: u64,
    pub min: u64,
    pub p50: u64,
    pub p90: u64,
    pub p99: u64,
    pub p999: u64,
    pub p9999: u64,
    pub max: u64,
    pub mean: f64,
}
