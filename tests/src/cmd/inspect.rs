//! `hil inspect F.mcap`: what a recording holds (its channels and their counts, gaps in the
//! numbering, the loop's events, the attachments and the spec), and a window of it as CSV or
//! Parquet for pandas ([`crate::export`]).

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Result, bail};
use bridge_runtime::cli::bad_input;
use serde::{Deserialize, Serialize};

use crate::recording::{Recording, gaps};

/// `hil inspect`.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
#[command(group(clap::ArgGroup::new("export").multiple(true)))]
pub struct InspectArgs {
    /// The recording.
    #[arg(value_name = "FILE.mcap")]
    pub recording: PathBuf,
    /// Also write the report as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the samples (each with the command that answered it) as CSV here.
    #[arg(long, group = "export")]
    pub csv: Option<PathBuf>,
    /// Write the same table as Parquet here (`pandas.read_parquet`).
    #[arg(long, group = "export", value_name = "FILE.parquet")]
    #[serde(default)]
    pub parquet: Option<PathBuf>,
    /// With --csv or --parquet: from this simulated time, s.
    #[arg(long, requires = "export", value_parser = bridge_runtime::cli::time_s)]
    pub from_s: Option<f64>,
    /// With --csv or --parquet: to this simulated time, s.
    #[arg(long, requires = "export", value_parser = bridge_runtime::cli::time_s)]
    pub to_s: Option<f64>,
}

/// What `hil inspect` says of a recording (`--json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct InspectReport {
    /// The file.
    pub path: String,
    /// Why it ends early (cut by a `kill -9`), or none: it is whole.
    pub truncated: Option<String>,
    /// The namespace of its topics.
    pub namespace: String,
    /// Simulated time of its first and last sample, s.
    pub sim_time_s: Option<[f64; 2]>,
    /// The channels: samples, commands, events.
    pub channels: Vec<ChannelReport>,
    /// The events by kind.
    pub events: BTreeMap<String, u64>,
    /// Messages of channels not ours, or that did not decode.
    pub foreign: u64,
    /// The metadata records.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// The attachments and their sizes, bytes.
    pub attachments: BTreeMap<String, usize>,
}

/// One channel's messages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ChannelReport {
    /// Its topic.
    pub topic: String,
    /// Messages.
    pub messages: u64,
    /// The first and last numbers (`seq`), if numbered.
    pub seq: Option<[u64; 2]>,
    /// Where the numbering skips: (expected, found), the first 100.
    pub gaps: Vec<(u64, u64)>,
    /// Gaps in all.
    pub gap_count: u64,
}

/// Inspects the recording; exit 1 when it is cut short, 2 when it is not one.
pub fn main(a: &InspectArgs) -> Result<()> {
    let r = Recording::read(&a.recording).map_err(bad_input)?;
    let report = report(a, &r);
    print(&report);
    if let Some(p) = &a.json {
        bridge_runtime::files::write_json(p, &report)?;
    }
    if let Some(p) = &a.csv {
        let rows = crate::export::write_csv(p, &r, (a.from_s, a.to_s))?;
        println!("  csv: {rows} samples to {}", p.display());
    }
    if let Some(p) = &a.parquet {
        let rows = crate::export::write_parquet(p, &r, (a.from_s, a.to_s))?;
        println!("  parquet: {rows} samples to {}", p.display());
    }
    if let Some(t) = &report.truncated {
        bail!("{} is truncated: {t}", a.recording.display());
    }
    Ok(())
}

fn report(a: &InspectArgs, r: &Recording) -> InspectReport {
    let channel = |topic: bridge_runtime::recording::Topic, seqs: Vec<u64>| {
        let g = gaps(seqs.iter().copied());
        ChannelReport {
            topic: topic.name(&r.namespace),
            messages: seqs.len() as u64,
            seq: seqs.first().zip(seqs.last()).map(|(a, b)| [*a, *b]),
            gap_count: g.len() as u64,
            gaps: g.into_iter().take(100).collect(),
        }
    };
    let mut events = BTreeMap::new();
    for e in &r.events {
        let kind = serde_json::to_value(&e.kind).ok().and_then(|v| v["event"].as_str().map(str::to_string));
        *events.entry(kind.unwrap_or_default()).or_insert(0) += 1;
    }
    let mut event_channel = channel(bridge_runtime::recording::Topic::Events, Vec::new());
    event_channel.messages = r.events.len() as u64;
    InspectReport {
        path: a.recording.display().to_string(),
        truncated: r.truncated.clone(),
        namespace: r.namespace.clone(),
        sim_time_s: r.samples.first().zip(r.samples.last()).map(|(a, b)| [a.sim_time_s, b.sim_time_s]),
        channels: vec![
            channel(bridge_runtime::recording::Topic::Sensor, r.samples.iter().map(|s| s.seq).collect()),
            channel(bridge_runtime::recording::Topic::Command, r.commands.iter().map(|c| c.1.seq).collect()),
            event_channel,
        ],
        events,
        foreign: r.foreign,
        metadata: r.metadata.clone(),
        attachments: r.attachments.iter().map(|(n, _, d)| (n.clone(), d.len())).collect(),
    }
}

fn print(r: &InspectReport) {
    let state = r.truncated.as_deref().map_or_else(|| "whole".to_string(), |t| format!("TRUNCATED: {t}"));
    println!("recording {} ({state})", r.path);
    let run = r.metadata.get("run");
    let get = |k: &str| run.and_then(|m| m.get(k)).map_or("?", String::as_str);
    println!("  namespace {}; {} Hz, lock-step {}, wait {}", r.namespace, get("rate_hz"), get("lockstep"), get("wait"));
    if let Some([a, b]) = r.sim_time_s {
        println!("  simulated time {a:.4} s to {b:.4} s");
    }
    for c in &r.channels {
        let seq = c.seq.map(|[a, b]| format!(", seq {a}..{b}")).unwrap_or_default();
        let gaps = if c.seq.is_none() {
            String::new()
        } else if c.gap_count == 0 {
            ", no gap".into()
        } else {
            format!(", {} GAPS (first {:?})", c.gap_count, c.gaps[0])
        };
        println!("  {:<24} {:>9} messages{seq}{gaps}", c.topic, c.messages);
    }
    let events: Vec<String> = r.events.iter().map(|(k, n)| format!("{k} {n}")).collect();
    println!("  events: {}", if events.is_empty() { "none".into() } else { events.join(", ") });
    let attached: Vec<String> = r.attachments.iter().map(|(n, b)| format!("{n} ({b} B)")).collect();
    println!("  attachments: {}", attached.join(", "));
    if r.foreign > 0 {
        println!("  {} messages not ours or not decoded", r.foreign);
    }
}
