//! `hil schema`: the JSON Schema of every file the bench writes and reads back, for the people
//! who script against them: generated from the serde types that write them, so that the schema
//! and the files cannot disagree.

use std::path::PathBuf;

use anyhow::Result;
use bridge::summary::{ControllerSummary, PlantSummary, RelaySummary, VizSummary};
use bridge_runtime::results::{ActiveReport, MarginReport, PassiveRecord, TrackReport};

use crate::session::SummaryJson;
use crate::spec::RunSpec;

/// `hil schema`.
#[derive(Debug, Clone, clap::Args)]
pub struct SchemaArgs {
    /// The folder.
    #[arg(long, default_value = "runs/schemas")]
    pub out: PathBuf,
}

/// Each file's name and its schema, by the type that writes it.
pub fn schemas() -> Vec<(&'static str, schemars::Schema)> {
    vec![
        ("summary.json", schemars::schema_for!(SummaryJson)),
        ("plant.json", schemars::schema_for!(PlantSummary)),
        ("controller.json", schemars::schema_for!(ControllerSummary)),
        ("viz.json", schemars::schema_for!(VizSummary)),
        ("relay.json", schemars::schema_for!(RelaySummary)),
        ("passive.json", schemars::schema_for!(Vec<PassiveRecord>)),
        ("active.json", schemars::schema_for!(ActiveReport)),
        ("track.json", schemars::schema_for!(TrackReport)),
        ("margin.json", schemars::schema_for!(MarginReport)),
        ("chaos.json", schemars::schema_for!(crate::chaos::ChaosReport)),
        ("stress.json", schemars::schema_for!(crate::stress::StressReport)),
        ("report.json", schemars::schema_for!(crate::scenario::TestReport)),
        ("inspect.json", schemars::schema_for!(crate::cmd::inspect::InspectReport)),
        ("replay.json", schemars::schema_for!(crate::cmd::replay::ReplayReport)),
        ("doctor.json", schemars::schema_for!(crate::doctor::DoctorReport)),
        ("run-spec", schemars::schema_for!(RunSpec)),
    ]
}

/// Writes `<file>.schema.json` for each into `out`.
pub fn main(a: &SchemaArgs) -> Result<()> {
    let out = &a.out;
    for (file, schema) in schemas() {
        let path = out.join(format!("{}.schema.json", file.trim_end_matches(".json")));
        bridge_runtime::files::write_json(&path, &schema)?;
        println!("{}", path.display());
    }
    Ok(())
}
