//! The live view: an extra subscriber of the bridge that nobody waits for.
//!
//! It drains its buffers every few milliseconds, never blocks the plant or the controller (their
//! samples overwrite the oldest in its buffer if it falls behind, and it counts those as lost).
//! Samples are
//! batched into columns (`send_columns`); the live view is decimated to a display rate, each
//! display bucket keeping the min and max of every channel, while `--full-rate` keeps every
//! sample (for `--save`). Nothing is dropped without being counted. It runs under SCHED_IDLE by
//! default and drains its buffers as rarely as they allow, so that it takes the CPU from the
//! loop's processes as seldom as possible.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Result;
use bridge::{Namespace, Observer, SensorSample, sensor_flags};
use rerun::{RecordingStream, TimeColumn};
use serde::Serialize;

use crate::layout::entity;

/// How the live view runs.
#[derive(Debug, Clone)]
pub struct LiveConfig {
    /// Namespace of the bridge.
    pub namespace: Namespace,
    /// Display buckets per second of simulated time (decimated mode).
    pub display_hz: f64,
    /// Keep every sample instead of decimating.
    pub full_rate: bool,
    /// Stop when the plant ends its run.
    pub exit_on_end: bool,
    /// Stop after this long, s (None: until a signal or the end of run).
    pub duration_s: Option<f64>,
    /// Flex plate stiffness for the spring force k·x, N/m.
    pub spring_stiffness_n_per_m: f64,
    /// Where the summary goes.
    pub summary: Option<PathBuf>,
    /// The longest time between two drains of the buffers, ms: viz wakes as rarely as its
    /// buffer allows (a quarter of the time the buffer holds at the rate samples come), so that
    /// it takes the CPU from the loop's processes as seldom as possible.
    pub poll_ms: u64,
}

/// What the live view saw.
#[derive(Debug, Clone, Default, Serialize)]
pub struct VizSummary {
    /// Sensor samples received.
    pub samples_received: u64,
    /// Samples lost (gaps in the sequence: the view fell behind, the loop did not wait).
    pub samples_lost: u64,
    /// Samples sent before the view joined a run.
    pub samples_before_join: u64,
    /// Samples folded into display buckets (decimated mode): drawn as min/max, not lost.
    pub samples_decimated: u64,
    /// Rows logged per channel.
    pub rows_logged: u64,
    /// Commands received.
    pub commands_received: u64,
    /// Commands lost (gaps in their sequence: the view fell behind).
    pub commands_lost: u64,
    /// Deadline misses flagged in the samples received.
    pub deadline_misses_seen: u64,
    /// Runs of the plant seen.
    pub plant_runs: u64,
    /// Whether every sample was logged (full rate) or decimated.
    pub full_rate: bool,
    /// Display rate of the decimated view, Hz of simulated time.
    pub display_hz: f64,
}

impl VizSummary {
    /// The counts in one line.
    pub fn line(&self) -> String {
        format!(
            "viz: {} samples received, {} lost, {} before joining, {} decimated into {} rows; {} commands received, {} lost; {} deadline misses seen",
            self.samples_received,
            self.samples_lost,
            self.samples_before_join,
            self.samples_decimated,
            self.rows_logged,
            self.commands_received,
            self.commands_lost,
            self.deadline_misses_seen
        )
    }
}

/// The channels of one row (a sample, or a display bucket's min or max).
const CHANNELS: usize = 12;

fn channels(s: &SensorSample, k: f64, demand: f64) -> [f64; CHANNELS] {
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

const PATHS: [&str; CHANNELS] = [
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
const BINS_US: [f64; 14] =
    [1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, f64::INFINITY];

/// Columns waiting to be sent.
#[derive(Default)]
struct Columns {
    ticks: Vec<i64>,
    times: Vec<f64>,
    values: Vec<Vec<f64>>,
    /// Values per row: 1 (full rate) or 2 (min, max).
    per_row: usize,
}

impl Columns {
    fn new(per_row: usize) -> Self {
        Self { ticks: Vec::new(), times: Vec::new(), values: vec![Vec::new(); CHANNELS], per_row }
    }

    fn send(&mut self, rec: &RecordingStream, misses: &mut Vec<(i64, f64, u64)>) -> Result<u64> {
        let rows = self.ticks.len() as u64;
        if rows > 0 {
            for (i, path) in PATHS.iter().enumerate() {
                let values = std::mem::take(&mut self.values[i]);
                let lengths = std::iter::repeat_n(self.per_row, self.ticks.len());
                rec.send_columns(
                    *path,
                    [
                        TimeColumn::new_sequence("tick", self.ticks.iter().copied()),
                        TimeColumn::new_duration_secs("sim_time", self.times.iter().copied()),
                    ],
                    rerun::Scalars::new(values).columns(lengths)?,
                )?;
            }
            self.ticks.clear();
            self.times.clear();
        }
        if !misses.is_empty() {
            let ticks: Vec<i64> = misses.iter().map(|m| m.0).collect();
            let times: Vec<f64> = misses.iter().map(|m| m.1).collect();
            let counts: Vec<f64> = misses.iter().map(|m| m.2 as f64).collect();
            rec.send_columns(
                entity::MISSES,
                [TimeColumn::new_sequence("tick", ticks), TimeColumn::new_duration_secs("sim_time", times)],
                rerun::Scalars::new(counts).columns_of_unit_batches()?,
            )?;
            misses.clear();
        }
        Ok(rows)
    }
}

/// A display bucket's running min and max.
struct Bucket {
    tick: i64,
    time: f64,
    until: f64,
    min: [f64; CHANNELS],
    max: [f64; CHANNELS],
    samples: u64,
}

/// Runs the live view until a signal, the end of the run, or the duration.
pub fn run(cfg: &LiveConfig, rec: &RecordingStream) -> Result<VizSummary> {
    let observer = Observer::open(&cfg.namespace, "viz", bridge::service::SENSOR_MAX_BUFFER)?;
    let mut summary = VizSummary { full_rate: cfg.full_rate, display_hz: cfg.display_hz, ..VizSummary::default() };
    let what = if cfg.full_rate {
        "every sample of the loop (full rate)".to_string()
    } else {
        format!(
            "the loop decimated to {} display buckets per second of simulated time: each point pair is the min and max of the samples in its bucket; `viz --full-rate` keeps every sample",
            cfg.display_hz
        )
    };
    rec.log_static(entity::ABOUT, &rerun::TextDocument::new(format!("Resonant EHA HIL, namespace {}: {what}. Timelines: `sim_time` (simulated seconds) and `tick` (plant tick).", cfg.namespace)))?;
    if !cfg.full_rate {
        for path in PATHS {
            rec.log_static(path, &rerun::SeriesLines::new().with_names(["min", "max"]))?;
        }
    }
    let mut columns = Columns::new(if cfg.full_rate { 1 } else { 2 });
    let mut bucket: Option<Bucket> = None;
    let bucket_s = 1.0 / cfg.display_hz.max(1e-3);
    let mut last_seq: Option<u64> = None;
    let mut last_demand = 0.0;
    let mut last_command: Option<u64> = None;
    let mut misses: Vec<(i64, f64, u64)> = Vec::new();
    let mut misses_in_flush = 0u64;
    let mut histogram = [0u64; BINS_US.len()];
    let started = Instant::now();
    let mut last_flush = Instant::now();
    let mut last_histogram = Instant::now();
    let mut in_outage = false;
    let mut last_wake = Instant::now();
    let mut drained = 0u64;
    let mut announced = false;
    loop {
        // Asked to stop: one last drain of what is already buffered, then out.
        let stop = bridge::signal::termination_requested()
            || cfg.duration_s.is_some_and(|d| started.elapsed().as_secs_f64() > d);
        while let Some(c) = observer.receive_command()? {
            if c.flags & bridge::command_flags::HANDSHAKE != 0 {
                continue;
            }
            summary.commands_received += 1;
            if let Some(last) = last_command
                && c.seq > last + 1
            {
                summary.commands_lost += c.seq - last - 1;
            }
            last_command = Some(c.seq);
            if c.torque_demand_nm.is_finite() {
                last_demand = c.torque_demand_nm;
            }
        }
        let mut ended = false;
        while let Some(s) = observer.receive_sample()? {
            if s.flags & sensor_flags::HANDSHAKE != 0 {
                continue;
            }
            if s.flags & sensor_flags::END_OF_RUN != 0 {
                if let Some(last) = last_seq
                    && s.seq > last + 1
                {
                    summary.samples_lost += s.seq - last - 1;
                }
                last_seq = None;
                ended = true;
                rec.set_time_sequence("tick", s.seq as i64);
                rec.set_duration_secs("sim_time", s.sim_time_s);
                rec.log(entity::EVENTS, &rerun::TextLog::new(format!("end of the plant's run after {} ticks", s.seq)))?;
                continue;
            }
            summary.samples_received += 1;
            drained += 1;
            match last_seq {
                None => {
                    summary.plant_runs += 1;
                    summary.samples_before_join += s.seq;
                }
                Some(last) if s.seq > last + 1 => {
                    summary.samples_lost += s.seq - last - 1;
                    rec.set_time_sequence("tick", s.seq as i64);
                    rec.set_duration_secs("sim_time", s.sim_time_s);
                    rec.log(
                        entity::EVENTS,
                        &rerun::TextLog::new(format!(
                            "the view fell behind: {} samples not drawn (the loop did not wait)",
                            s.seq - last - 1
                        ))
                        .with_level("WARN"),
                    )?;
                }
                Some(last) if s.seq <= last => {
                    summary.plant_runs += 1;
                    summary.samples_before_join += s.seq;
                }
                Some(_) => {}
            }
            last_seq = Some(s.seq);
            if s.flags & sensor_flags::COMMAND_MISSING != 0 {
                summary.deadline_misses_seen += 1;
                misses_in_flush += 1;
                misses.push((s.seq as i64, s.sim_time_s, summary.deadline_misses_seen));
            }
            let safe = s.flags & sensor_flags::SAFE_STATE != 0 && s.seq > 0;
            if safe != in_outage {
                in_outage = safe;
                rec.set_time_sequence("tick", s.seq as i64);
                rec.set_duration_secs("sim_time", s.sim_time_s);
                let text = if safe {
                    "controller silent: the plant holds its safe torque"
                } else {
                    "controller answering again"
                };
                rec.log(entity::EVENTS, &rerun::TextLog::new(text).with_level(if safe { "WARN" } else { "INFO" }))?;
            }
            if s.round_trip_ns > 0 {
                let us = f64::from(s.round_trip_ns) * 1e-3;
                let bin = BINS_US.iter().position(|edge| us <= *edge).unwrap_or(BINS_US.len() - 1);
                histogram[bin] += 1;
            }
            let values = channels(&s, cfg.spring_stiffness_n_per_m, last_demand);
            if cfg.full_rate {
                columns.ticks.push(s.seq as i64);
                columns.times.push(s.sim_time_s);
                for (i, v) in values.iter().enumerate() {
                    columns.values[i].push(*v);
                }
                continue;
            }
            match &mut bucket {
                Some(b) if s.sim_time_s < b.until => {
                    for ((lo, hi), v) in b.min.iter_mut().zip(b.max.iter_mut()).zip(values) {
                        *lo = lo.min(v);
                        *hi = hi.max(v);
                    }
                    b.samples += 1;
                }
                _ => {
                    if let Some(b) = bucket.take() {
                        close_bucket(&mut columns, &b, &mut summary);
                    }
                    let start = (s.sim_time_s / bucket_s).floor() * bucket_s;
                    bucket = Some(Bucket {
                        tick: s.seq as i64,
                        time: s.sim_time_s,
                        until: start + bucket_s,
                        min: values,
                        max: values,
                        samples: 1,
                    });
                }
            }
        }
        if misses_in_flush > 0 && last_flush.elapsed() >= Duration::from_millis(100) {
            if let Some(&(tick, time, _)) = misses.last() {
                rec.set_time_sequence("tick", tick);
                rec.set_duration_secs("sim_time", time);
                rec.log(
                    entity::EVENTS,
                    &rerun::TextLog::new(format!("{misses_in_flush} deadline misses (last at tick {tick})"))
                        .with_level("WARN"),
                )?;
            }
            misses_in_flush = 0;
        }
        if last_flush.elapsed() >= Duration::from_millis(100) || ended {
            summary.rows_logged += columns.send(rec, &mut misses)?;
            last_flush = Instant::now();
        }
        if last_histogram.elapsed() >= Duration::from_secs(1) || ended {
            log_histogram(rec, &histogram, last_seq)?;
            last_histogram = Instant::now();
        }
        if !announced && let Some(seq) = last_seq {
            println!("viz: receiving samples (tick {seq})");
            announced = true;
        }
        if stop || (ended && cfg.exit_on_end) {
            break;
        }
        // A quarter of what the buffer holds at the current sample rate, at most poll_ms.
        let rate = drained as f64 / last_wake.elapsed().as_secs_f64().max(1e-3);
        last_wake = Instant::now();
        drained = 0;
        let holds_ms = bridge::service::SENSOR_MAX_BUFFER as f64 / rate.max(1.0) * 1e3;
        let sleep_ms = (holds_ms / 4.0).clamp(1.0, cfg.poll_ms as f64);
        std::thread::sleep(Duration::from_secs_f64(sleep_ms * 1e-3));
    }
    if let Some(b) = bucket.take() {
        close_bucket(&mut columns, &b, &mut summary);
    }
    summary.rows_logged += columns.send(rec, &mut misses)?;
    log_histogram(rec, &histogram, last_seq)?;
    rec.log(entity::EVENTS, &rerun::TextLog::new(summary.line()))?;
    Ok(summary)
}

fn close_bucket(columns: &mut Columns, b: &Bucket, summary: &mut VizSummary) {
    columns.ticks.push(b.tick);
    columns.times.push(b.time);
    for ((column, lo), hi) in columns.values.iter_mut().zip(b.min).zip(b.max) {
        column.push(lo);
        column.push(hi);
    }
    summary.samples_decimated += b.samples;
}

fn log_histogram(rec: &RecordingStream, histogram: &[u64; BINS_US.len()], at: Option<u64>) -> Result<()> {
    if let Some(seq) = at {
        rec.set_time_sequence("tick", seq as i64);
    }
    let counts: Vec<f64> = histogram.iter().map(|c| *c as f64).collect();
    let edges: Vec<f64> = BINS_US.iter().map(|e| if e.is_finite() { *e } else { 10_000.0 }).collect();
    rec.log(entity::HISTOGRAM, &rerun::BarChart::new(counts).with_abscissa(edges))?;
    Ok(())
}
