//! A run's recording (`--record F.mcap`) read back: its samples, commands, events, metadata and
//! attachments, as the plant wrote them ([`bridge_runtime::recording`]). A file cut short (a `kill -9`) is
//! read up to its last whole record and said to be truncated.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Result, anyhow};
use bridge::sample::{Command, SensorSample};
use bridge_runtime::recording::{LoopEvent, Topic, command_from_cdr, sensor_from_cdr};

/// The largest recording read, bytes (a minute at 100 kHz is well under it).
pub const MAX_RECORDING_BYTES: u64 = 8 << 30;

/// A recording, read.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// The namespace of its topics.
    pub namespace: String,
    /// The samples, in the order written.
    pub samples: Vec<SensorSample>,
    /// The commands and when each was received (CLOCK_MONOTONIC ns).
    pub commands: Vec<(u64, Command)>,
    /// The loop's events.
    pub events: Vec<LoopEvent>,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Attachments: name, media type, bytes.
    pub attachments: Vec<(String, String, Vec<u8>)>,
    /// Why the file ends early, if it does (no footer: cut short).
    pub truncated: Option<String>,
    /// Messages on channels that are not ours, or that did not decode.
    pub foreign: u64,
}

impl Recording {
    /// Reads a recording (at most [`MAX_RECORDING_BYTES`]).
    pub fn read(path: &Path) -> Result<Self> {
        let len = std::fs::metadata(path).map_err(|e| anyhow!("{}: {e}", path.display()))?.len();
        if len > MAX_RECORDING_BYTES {
            anyhow::bail!("{}: {len} bytes, more than a recording's {MAX_RECORDING_BYTES}", path.display());
        }
        let bytes = std::fs::read(path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
        Self::parse(&bytes).map_err(|e| anyhow!("{}: {e}", path.display()))
    }

    /// Parses a recording's bytes; records after a cut are not there, and the cut is noted.
    pub fn parse(bytes: &[u8]) -> Result<Self> {
        let records = mcap::read::ChunkFlattener::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())?;
        let mut r = Recording::default();
        let mut topics: BTreeMap<u16, Option<Topic>> = BTreeMap::new();
        let mut footer = false;
        for record in records {
            let record = match record {
                Ok(record) => record,
                Err(e) => {
                    r.truncated = Some(format!("cut after {} messages: {e}", r.messages()));
                    break;
                }
            };
            match record {
                mcap::records::Record::Channel(c) => {
                    let (ns, suffix) = c.topic.rsplit_once('/').unwrap_or(("", c.topic.as_str()));
                    r.namespace = ns.to_string();
                    topics.insert(c.id, Topic::ALL.into_iter().find(|t| t.suffix() == suffix));
                }
                mcap::records::Record::Message { header, data } => {
                    r.message(topics.get(&header.channel_id).copied().flatten(), header.log_time, &data);
                }
                mcap::records::Record::Metadata(m) => {
                    r.metadata.insert(m.name, m.metadata);
                }
                mcap::records::Record::Attachment { header, data, .. } => {
                    r.attachments.push((header.name, header.media_type, data.into_owned()));
                }
                mcap::records::Record::Footer(_) => footer = true,
                _ => {}
            }
        }
        if !footer && r.truncated.is_none() {
            r.truncated = Some(format!("cut after {} messages: no footer", r.messages()));
        }
        Ok(r)
    }

    fn message(&mut self, topic: Option<Topic>, log_time: u64, data: &[u8]) {
        let known = match topic {
            Some(Topic::Sensor) => sensor_from_cdr(data).map(|s| self.samples.push(s)),
            Some(Topic::Command) => command_from_cdr(data).map(|c| self.commands.push((log_time, c))),
            Some(Topic::Events) => serde_json::from_slice(data).ok().map(|e| self.events.push(e)),
            None => None,
        };
        self.foreign += u64::from(known.is_none());
    }

    /// Messages read.
    pub fn messages(&self) -> usize {
        self.samples.len() + self.commands.len() + self.events.len()
    }

    /// An attachment's text, by name.
    pub fn attachment(&self, name: &str) -> Option<&str> {
        self.attachments.iter().find(|a| a.0 == name).and_then(|a| std::str::from_utf8(&a.2).ok())
    }

    /// Whether it holds an attachment of this name.
    pub fn holds(&self, name: &str) -> bool {
        self.attachments.iter().any(|a| a.0 == name)
    }

    /// An attachment's text, or why not, naming it: missing, or not text.
    pub fn attached_text(&self, name: &str) -> Result<&str> {
        let (_, _, data) = self
            .attachments
            .iter()
            .find(|a| a.0 == name)
            .ok_or_else(|| anyhow!("the recording does not hold its attachment {name}"))?;
        std::str::from_utf8(data).map_err(|e| anyhow!("the recording's attachment {name} is not text: {e}"))
    }
}

/// Where a sequence of numbers skips: each gap as (the number expected, the number found).
pub fn gaps(seqs: impl Iterator<Item = u64>) -> Vec<(u64, u64)> {
    let mut out = Vec::new();
    let mut next: Option<u64> = None;
    for s in seqs {
        if let Some(n) = next
            && s != n
        {
            out.push((n, s));
        }
        next = Some(s.wrapping_add(1));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_are_where_a_number_is_not_the_one_after_the_last() {
        assert_eq!(gaps([0, 1, 2, 3].into_iter()), vec![]);
        assert_eq!(gaps([0, 1, 3, 4, 4].into_iter()), vec![(2, 3), (5, 4)]);
        assert_eq!(gaps(std::iter::empty()), vec![]);
    }
}
