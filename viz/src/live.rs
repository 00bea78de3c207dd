//! The live view: an extra subscriber of the bridge that nobody waits for.
//!
//! It never blocks the plant or the controller: their samples overwrite the oldest in its buffer
//! if it falls behind, and it counts those as lost. Samples are batched into columns
//! (`send_columns`); the live view is decimated to a display rate, each display bucket keeping
//! the min and max of every channel, while `--full-rate` keeps every sample (for `--save`).
//! Nothing is dropped without being counted.
//!
//! On a machine whose cores the loop keeps busy, any CPU time viz takes is taken from the loop,
//! so viz works only in the loop's idle gap: the samples carry the plant's schedule
//! (t_k = t_0 + k·T), and viz wakes just after a tick has been answered, works until shortly
//! before the next tick ([`Gap`]), and sends at most one chunk to Rerun per wake, so that the
//! Rerun SDK's own threads (batcher, forwarder, file writer) get one chunk's work at a time,
//! started in the gap (when they run is the scheduler's choice). Where the period leaves no
//! usable gap (above ~30 kHz, or in lock-step) it drains at `poll_ms` instead. `hil stress
//! --viz` measures what is left.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Result;
use bridge::{Namespace, Observer, SensorSample, clock, sensor_flags};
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
    /// Time between two drains of the buffers, ms (each drain lands in the loop's idle gap).
    pub poll_ms: u64,
    /// Time between two sends of the collected columns to Rerun, ms.
    pub flush_ms: u64,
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
    /// Wakes that landed in the loop's idle gap.
    pub gap_wakes: u64,
    /// Wakes that came too late for their gap and waited for the next one.
    pub late_wakes: u64,
    /// Wakes without a usable gap (no schedule known yet, lock-step, or a period too short).
    pub ungapped_wakes: u64,
    /// Wakes whose work ran past the end of their gap.
    pub overran_wakes: u64,
    /// The longest work of one wake, µs.
    pub longest_wake_us: f64,
}

impl VizSummary {
    /// The counts in one line.
    pub fn line(&self) -> String {
        format!(
            "viz: {} samples received, {} lost, {} before joining, {} decimated into {} rows; {} commands received, {} lost; {} deadline misses seen; {} wakes in the loop's gap, {} late, {} without a gap, {} overran (longest {:.0} µs)",
            self.samples_received,
            self.samples_lost,
            self.samples_before_join,
            self.samples_decimated,
            self.rows_logged,
            self.commands_received,
            self.commands_lost,
            self.deadline_misses_seen,
            self.gap_wakes,
            self.late_wakes,
            self.ungapped_wakes,
            self.overran_wakes,
            self.longest_wake_us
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

/// Columns being collected.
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

    /// Moves the collected rows (and the misses) into one batch per entity; returns the rows.
    fn take(&mut self, batches: &mut VecDeque<Batch>, misses: &mut Vec<(i64, f64, u64)>) -> u64 {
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
struct Batch {
    path: &'static str,
    ticks: Vec<i64>,
    times: Vec<f64>,
    values: Vec<f64>,
    per_row: usize,
}

impl Batch {
    fn send(self, rec: &RecordingStream) -> Result<()> {
        let lengths = std::iter::repeat_n(self.per_row, self.ticks.len());
        rec.send_columns(
            self.path,
            [TimeColumn::new_sequence("tick", self.ticks), TimeColumn::new_duration_secs("sim_time", self.times)],
            rerun::Scalars::new(self.values).columns(lengths)?,
        )?;
        Ok(())
    }
}

/// The plant's schedule as its samples tell it (each is stamped with its scheduled time
/// t_k = t_0 + k·T), and the idle gap of each period: from [`Gap::OFFSET_NS`] after t_k (the
/// sample has been answered and the model stepped) to [`Gap::GUARD_NS`] before t_(k+1).
#[derive(Debug, Default, Clone, Copy)]
struct Gap {
    /// The newest sample: (seq, tick time, ns).
    anchor: Option<(u64, u64)>,
    period_ns: Option<u64>,
}

impl Gap {
    /// The gap starts this long after a tick: the round trip and the step take ~2 µs (p50).
    const OFFSET_NS: u64 = 5_000;
    /// ... and ends this long before the next one (waking the loop's process back takes a few µs).
    const GUARD_NS: u64 = 15_000;
    /// A gap shorter than this is not worth waking for.
    const MIN_NS: u64 = 10_000;

    fn observe(&mut self, seq: u64, tick_ns: u64) {
        self.period_ns = match self.anchor {
            Some((s0, t0)) if seq > s0 && tick_ns > t0 => Some((tick_ns - t0) / (seq - s0)),
            Some((s0, _)) if seq > s0 => self.period_ns,
            _ => None, // a new run, or the first sample
        };
        self.anchor = Some((seq, tick_ns));
    }

    /// The first gap that starts at least `after_ns` from `now_ns`: (start, end), ns.
    fn next(&self, now_ns: u64, after_ns: u64) -> Option<(u64, u64)> {
        let ((_, t0), period) = (self.anchor?, self.period_ns?);
        if period < Self::OFFSET_NS + Self::GUARD_NS + Self::MIN_NS {
            return None; // above ~30 kHz, or lock-step (stamped as fast as it goes)
        }
        let target = now_ns + after_ns;
        let k = target.saturating_sub(t0 + Self::OFFSET_NS).div_ceil(period);
        let tick = t0 + k * period;
        Some((tick + Self::OFFSET_NS, tick + period - Self::GUARD_NS))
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
    let mut batches: VecDeque<Batch> = VecDeque::new();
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
    let mut announced = false;
    let mut gap = Gap::default();
    // The end of this wake's gap (None: no gap known, work until drained).
    let mut work_until: Option<u64> = None;
    let flush_every = Duration::from_millis(cfg.flush_ms);
    let mut woke = clock::now_ns();
    loop {
        // Asked to stop: one last drain of what is already buffered, then out.
        let stop = bridge::signal::termination_requested()
            || cfg.duration_s.is_some_and(|d| started.elapsed().as_secs_f64() > d);
        let in_gap = |until: Option<u64>| until.is_none_or(|u| clock::now_ns() < u);
        // One chunk per wake, first: Rerun's threads then do their part in the same gap.
        if in_gap(work_until)
            && let Some(batch) = batches.pop_front()
        {
            batch.send(rec)?;
        }
        let mut ended = false;
        let mut behind = false;
        loop {
            if !stop && !in_gap(work_until) {
                behind = true;
                break;
            }
            let command = observer.receive_command()?;
            if let Some(c) = command
                && c.flags & bridge::command_flags::HANDSHAKE == 0
            {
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
            let Some(s) = observer.receive_sample()? else {
                if command.is_none() {
                    break;
                }
                continue;
            };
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
                gap = Gap::default();
                ended = true;
                rec.set_time_sequence("tick", s.seq as i64);
                rec.set_duration_secs("sim_time", s.sim_time_s);
                rec.log(entity::EVENTS, &rerun::TextLog::new(format!("end of the plant's run after {} ticks", s.seq)))?;
                continue;
            }
            summary.samples_received += 1;
            gap.observe(s.seq, s.tick_time_ns);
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
        if last_flush.elapsed() >= flush_every || ended {
            if misses_in_flush > 0
                && let Some(&(tick, time, _)) = misses.last()
            {
                rec.set_time_sequence("tick", tick);
                rec.set_duration_secs("sim_time", time);
                rec.log(
                    entity::EVENTS,
                    &rerun::TextLog::new(format!("{misses_in_flush} deadline misses (last at tick {tick})"))
                        .with_level("WARN"),
                )?;
                misses_in_flush = 0;
            }
            summary.rows_logged += columns.take(&mut batches, &mut misses);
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
        let done = clock::now_ns();
        summary.longest_wake_us = summary.longest_wake_us.max(done.saturating_sub(woke) as f64 * 1e-3);
        if work_until.is_some_and(|end| done > end) {
            summary.overran_wakes += 1;
        }
        // Sleep into the next gap: at once if work is left, else after the poll interval.
        let after_ns = if behind || !batches.is_empty() { 0 } else { cfg.poll_ms * 1_000_000 };
        match gap.next(clock::now_ns(), after_ns) {
            Some((start, end)) => {
                clock::sleep_until_ns(start);
                woke = clock::now_ns();
                if woke + Gap::MIN_NS / 2 < end {
                    summary.gap_wakes += 1;
                } else {
                    summary.late_wakes += 1;
                }
                work_until = Some(end);
            }
            None => {
                clock::sleep_until_ns(clock::now_ns() + after_ns.max(1_000_000));
                woke = clock::now_ns();
                summary.ungapped_wakes += 1;
                work_until = None;
            }
        }
    }
    if let Some(b) = bucket.take() {
        close_bucket(&mut columns, &b, &mut summary);
    }
    summary.rows_logged += columns.take(&mut batches, &mut misses);
    for batch in batches {
        batch.send(rec)?;
    }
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

#[cfg(test)]
mod tests {
    use super::Gap;

    #[test]
    fn the_gap_follows_the_plants_schedule() {
        let mut gap = Gap::default();
        assert_eq!(gap.next(0, 0), None); // nothing seen yet
        // 10 kHz from t0 = 1 s: samples 5 and 7.
        gap.observe(5, 1_000_000_000 + 500_000);
        assert_eq!(gap.next(0, 0), None); // one sample gives no period
        gap.observe(7, 1_000_000_000 + 700_000);
        let now = 1_000_000_000 + 731_000; // inside tick 7's period, past its gap's start
        let (start, end) = gap.next(now, 0).unwrap();
        assert_eq!(start, 1_000_000_000 + 800_000 + Gap::OFFSET_NS); // tick 8's gap
        assert_eq!(end, 1_000_000_000 + 900_000 - Gap::GUARD_NS);
        let (later, _) = gap.next(now, 10_000_000).unwrap(); // 10 ms on: tick 108's gap
        assert_eq!(later, 1_000_000_000 + 10_800_000 + Gap::OFFSET_NS);
        // A new run (sequence restarts) forgets the period until it is seen again.
        gap.observe(0, 5_000_000_000);
        assert_eq!(gap.next(now, 0), None);
    }

    #[test]
    fn no_gap_where_the_period_is_too_short_or_in_lock_step() {
        let mut gap = Gap::default();
        gap.observe(0, 1_000_000);
        gap.observe(1, 1_010_000); // 100 kHz
        assert_eq!(gap.next(2_000_000, 0), None);
        let mut lockstep = Gap::default();
        lockstep.observe(0, 1_000_000);
        lockstep.observe(1, 1_002_000); // stamped as fast as it runs
        assert_eq!(lockstep.next(2_000_000, 0), None);
    }
}
