//! The live view's rows: the channels of a sample, display buckets (min and max of each channel),
//! the columns they are collected in and the chunks that go to Rerun, and the round-trip
//! histogram.

use std::collections::VecDeque;

use anyhow::Result;
use bridge::SensorSample;
use bridge::summary::VizSummary;
use rerun::{RecordingStream, TimeColumn};

use crate::layout::entity;

/// The channels of one row (a sample, or a display bucket's min or max).
pub(super) const CHANNELS: usize = 12;

pub(super) fn channels(s: &SensorSample, k: f64, demand: f64) -> [f64; CHANNELS] {
    let c = &s.channels;
    [
        c.load_cell_force_n,
        k * c.test_machine_position_m,
        c.p1_pa * 1e-5,
        c.p2_pa * 1e-5,
        c.test_machine_position_m * 1e3,
        c.cylinder_extension_m * 1e3,
        c.resolver_angle_rad,
        c.motor_speed_rad_per_s,
        c.motor_current_a,
        demand,
        s.applied_torque_nm,
        f64::from(s.round_trip_ns) * 1e-3,
    ]
}

pub(super) const PATHS: [&str; CHANNELS] = [
    entity::LOAD_CELL,
    entity::SPRING,
    entity::P1,
    entity::P2,
    entity::LVDT_MACHINE,
    entity::LVDT_CYLINDER,
    entity::RESOLVER,
    entity::SPEED,
    entity::CURRENT,
    entity::DEMAND,
    entity::APPLIED,
    entity::ROUND_TRIP,
];

/// Round-trip histogram bins, µs (upper edges; the last bin takes the rest).
pub(super) const BINS_US: [f64; 14] =
    [1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, f64::INFINITY];

/// Columns being collected.
#[derive(Default)]
pub(super) struct Columns {
    pub ticks: Vec<i64>,
    pub times: Vec<f64>,
    pub values: Vec<Vec<f64>>,
    /// Values per row: 1 (full rate) or 2 (min, max).
    per_row: usize,
}

impl Columns {
    pub fn new(per_row: usize) -> Self {
        Self { ticks: Vec::new(), times: Vec::new(), values: vec![Vec::new(); CHANNELS], per_row }
    }

    /// Moves the collected rows (and the misses) into one batch per entity; returns the rows.
    pub fn take(&mut self, batches: &mut VecDeque<Batch>, misses: &mut Vec<(i64, f64, u64)>) -> u64 {
        let rows = self.ticks.len() as u64;
        // Pieces of at most BATCH_ROWS rows: each is built within one wake's gap.
        for start in (0..self.ticks.len()).step_by(BATCH_ROWS) {
            let end = (start + BATCH_ROWS).min(self.ticks.len());
            for (i, path) in PATHS.iter().enumerate() {
                batches.push_back(Batch {
                    path,
                    ticks: self.ticks[start..end].to_vec(),
                    times: self.times[start..end].to_vec(),
                    values: self.values[i][start * self.per_row..end * self.per_row].to_vec(),
                    per_row: self.per_row,
                });
            }
        }
        self.ticks.clear();
        self.times.clear();
        self.values.iter_mut().for_each(Vec::clear);
        if !misses.is_empty() {
            batches.push_back(Batch {
                path: entity::MISSES,
                ticks: misses.iter().map(|m| m.0).collect(),
                times: misses.iter().map(|m| m.1).collect(),
                values: misses.iter().map(|m| m.2 as f64).collect(),
                per_row: 1,
            });
            misses.clear();
        }
        rows
    }
}

/// Most rows in one chunk.
const BATCH_ROWS: usize = 1000;

/// One entity's columns, waiting to go to Rerun as one chunk.
pub(super) struct Batch {
    path: &'static str,
    ticks: Vec<i64>,
    times: Vec<f64>,
    values: Vec<f64>,
    per_row: usize,
}

impl Batch {
    pub fn send(self, rec: &RecordingStream) -> Result<()> {
        let lengths = std::iter::repeat_n(self.per_row, self.ticks.len());
        rec.send_columns(
            self.path,
            [TimeColumn::new_sequence("tick", self.ticks), TimeColumn::new_duration_secs("sim_time", self.times)],
            rerun::Scalars::new(self.values).columns(lengths)?,
        )?;
        Ok(())
    }
}

/// A display bucket's running min and max.
pub(super) struct Bucket {
    pub tick: i64,
    pub time: f64,
    pub until: f64,
    pub min: [f64; CHANNELS],
    pub max: [f64; CHANNELS],
    pub samples: u64,
}

pub(super) fn close_bucket(columns: &mut Columns, b: &Bucket, summary: &mut VizSummary) {
    columns.ticks.push(b.tick);
    columns.times.push(b.time);
    for ((column, lo), hi) in columns.values.iter_mut().zip(b.min).zip(b.max) {
        column.push(lo);
        column.push(hi);
    }
    summary.samples_decimated += b.samples;
}

pub(super) fn log_histogram(rec: &RecordingStream, histogram: &[u64; BINS_US.len()], at: Option<u64>) -> Result<()> {
    if let Some(seq) = at {
        rec.set_time_sequence("tick", seq as i64);
    }
    let counts: Vec<f64> = histogram.iter().map(|c| *c as f64).collect();
    let edges: Vec<f64> = BINS_US.iter().map(|e| if e.is_finite() { *e } else { 10_000.0 }).collect();
    rec.log(entity::HISTOGRAM, &rerun::BarChart::new(counts).with_abscissa(edges))?;
    Ok(())
}
