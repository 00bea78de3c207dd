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
use std::time::{Duration, Instant};

use anyhow::Result;
use bridge::summary::VizSummary;
use bridge::{Command, Namespace, Observer, SensorSample, clock, sensor_flags};
use bridge_runtime::sequence::{SequenceTracker, Step};
use rerun::RecordingStream;

use crate::layout::entity;

mod columns;
mod gap;

use columns::{BINS_US, Batch, Bucket, Columns, PATHS, channels, close_bucket, log_histogram};
use gap::Gap;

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
    /// Time between two drains of the buffers, ms (each drain lands in the loop's idle gap).
    pub poll_ms: u64,
    /// Time between two sends of the collected columns to Rerun, ms.
    pub flush_ms: u64,
}

/// What one drain of the buffers found.
struct Drained {
    /// The plant ended its run.
    ended: bool,
    /// The gap ended with samples still waiting.
    behind: bool,
}

/// The live view between its start and its end.
struct LiveView<'a> {
    cfg: &'a LiveConfig,
    rec: &'a RecordingStream,
    observer: Observer,
    /// The owners' announcements of live parameter changes (none where they cannot be heard).
    changes: Option<bridge_runtime::parameter_services::ParamChanges>,
    /// The tick period, s, as the samples give it (for a change's simulated time).
    tick_s: f64,
    summary: VizSummary,
    columns: Columns,
    batches: VecDeque<Batch>,
    bucket: Option<Bucket>,
    samples: SequenceTracker,
    commands: SequenceTracker,
    last_demand: f64,
    misses: Vec<(i64, f64, u64)>,
    misses_in_flush: u64,
    histogram: [u64; BINS_US.len()],
    last_flush: Instant,
    last_histogram: Instant,
    in_outage: bool,
    announced: bool,
    gap: Gap,
    /// The end of this wake's gap (None: no gap known, work until drained).
    work_until: Option<u64>,
    woke: u64,
}

/// Runs the live view until a signal, the end of the run, or the duration.
pub fn run(cfg: &LiveConfig, rec: &RecordingStream) -> Result<VizSummary> {
    let mut view = LiveView::open(cfg, rec)?;
    let started = Instant::now();
    loop {
        // Asked to stop: one last drain of what is already buffered, then out.
        let stop = bridge::signal::termination_requested()
            || cfg.duration_s.is_some_and(|d| started.elapsed().as_secs_f64() > d);
        // One chunk per wake, first: Rerun's threads then do their part in the same gap.
        if view.in_gap()
            && let Some(batch) = view.batches.pop_front()
        {
            batch.send(rec)?;
        }
        let drained = view.drain(stop)?;
        view.mark_changes()?;
        view.flush_if_due(drained.ended)?;
        if stop || (drained.ended && cfg.exit_on_end) {
            break;
        }
        view.sleep_into_next_gap(drained.behind);
    }
    view.finish()
}

impl<'a> LiveView<'a> {
    fn open(cfg: &'a LiveConfig, rec: &'a RecordingStream) -> Result<Self> {
        // The changes first: once viz has subscribed to the samples, hil may start the plant,
        // which must not find a service of viz's half created.
        let changes = bridge_runtime::parameter_services::ParamChanges::open(&cfg.namespace, "viz-tuning")
            .inspect_err(|e| println!("viz: parameter changes not marked: {e}"))
            .ok();
        let observer = Observer::open(&cfg.namespace, "viz", bridge::service::SENSOR_MAX_BUFFER)?;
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
        Ok(Self {
            cfg,
            rec,
            observer,
            changes,
            tick_s: 0.0,
            summary: VizSummary { full_rate: cfg.full_rate, display_hz: cfg.display_hz, ..VizSummary::default() },
            columns: Columns::new(if cfg.full_rate { 1 } else { 2 }),
            batches: VecDeque::new(),
            bucket: None,
            samples: SequenceTracker::new(),
            commands: SequenceTracker::new(),
            last_demand: 0.0,
            misses: Vec::new(),
            misses_in_flush: 0,
            histogram: [0; BINS_US.len()],
            last_flush: Instant::now(),
            last_histogram: Instant::now(),
            in_outage: false,
            announced: false,
            gap: Gap::default(),
            work_until: None,
            woke: clock::now_ns(),
        })
    }

    fn in_gap(&self) -> bool {
        self.work_until.is_none_or(|u| clock::now_ns() < u)
    }

    /// Takes what is buffered until the gap ends (or all of it when stopping).
    fn drain(&mut self, stop: bool) -> Result<Drained> {
        let mut drained = Drained { ended: false, behind: false };
        loop {
            if !stop && !self.in_gap() {
                drained.behind = true;
                return Ok(drained);
            }
            let command = self.observer.receive_command()?;
            if let Some(c) = command {
                self.take_command(&c);
            }
            let Some(s) = self.observer.receive_sample()? else {
                if command.is_none() {
                    return Ok(drained);
                }
                continue;
            };
            if s.flags & sensor_flags::HANDSHAKE != 0 {
                self.samples.reset(); // a new run starts, whatever became of the last
                continue;
            }
            if s.flags & sensor_flags::END_OF_RUN != 0 {
                self.end_of_run(&s)?;
                drained.ended = true;
                continue;
            }
            self.take_sample(&s)?;
        }
    }

    fn take_command(&mut self, c: &Command) {
        if c.flags & bridge::command_flags::HANDSHAKE != 0 {
            return;
        }
        self.summary.commands_received += 1;
        match self.commands.observe(c.seq) {
            Step::Gap { missing } => self.summary.commands_lost += missing,
            Step::Repeat => self.summary.commands_duplicate += 1,
            _ => {}
        }
        if c.torque_demand_nm.is_finite() {
            self.last_demand = c.torque_demand_nm;
        }
    }

    fn end_of_run(&mut self, s: &SensorSample) -> Result<()> {
        let seen = self.samples.last().is_some();
        let missing = self.samples.end(s.seq);
        if seen {
            self.summary.samples_lost += missing;
        }
        self.gap = Gap::default();
        self.event(s, &format!("end of the plant's run after {} ticks", s.seq), "INFO")
    }

    /// Marks each live parameter change announced, on the timelines at its tick.
    fn mark_changes(&mut self) -> Result<()> {
        let Some(c) = &self.changes else { return Ok(()) };
        while let Some(r) = c.receive()? {
            self.summary.parameter_changes += 1;
            let name = bridge::params::text(&r.name).unwrap_or("?");
            self.rec.set_time_sequence("tick", r.tick as i64);
            self.rec.set_duration_secs("sim_time", (r.tick + 1) as f64 * self.tick_s);
            let owner = r.owner().map_or_else(String::new, |o| format!(" ({o})"));
            let text = format!("{name} = {} {} from tick {}{owner}", r.value, r.was(), r.tick);
            self.rec.log(entity::EVENTS, &rerun::TextLog::new(text).with_level("INFO"))?;
        }
        Ok(())
    }

    /// Logs a text event at the sample's time.
    fn event(&self, s: &SensorSample, text: &str, level: &str) -> Result<()> {
        self.rec.set_time_sequence("tick", s.seq as i64);
        self.rec.set_duration_secs("sim_time", s.sim_time_s);
        self.rec.log(entity::EVENTS, &rerun::TextLog::new(text).with_level(level))?;
        Ok(())
    }

    /// Counts a sample, its gaps and its events, and adds it to the rows.
    fn take_sample(&mut self, s: &SensorSample) -> Result<()> {
        self.summary.samples_received += 1;
        self.tick_s = s.sim_time_s / (s.seq + 1) as f64;
        match self.samples.observe(s.seq) {
            Step::First { skipped } | Step::Restart { skipped } => {
                self.summary.plant_runs += 1;
                self.summary.samples_before_join += skipped;
            }
            Step::Repeat => {
                self.summary.samples_duplicate += 1; // the same sample again: drawn once
                return Ok(());
            }
            Step::Gap { missing } => {
                self.summary.samples_lost += missing;
                let text = format!("the view fell behind: {missing} samples not drawn (the loop did not wait)");
                self.event(s, &text, "WARN")?;
            }
            Step::Next | Step::Jump { .. } => {}
        }
        // After the repeat check: the same sample again would tell the gap no period.
        self.gap.observe(s.seq, s.tick_time_ns);
        if s.flags & !sensor_flags::KNOWN != 0 {
            self.summary.samples_rejected += 1; // from a plant this build does not know: not drawn
            return Ok(());
        }
        if s.flags & sensor_flags::COMMAND_MISSING != 0 {
            self.summary.deadline_misses_seen += 1;
            self.misses_in_flush += 1;
            self.misses.push((s.seq as i64, s.sim_time_s, self.summary.deadline_misses_seen));
        }
        let safe = s.flags & sensor_flags::SAFE_STATE != 0 && s.seq > 0;
        if safe != self.in_outage {
            self.in_outage = safe;
            let (text, level) = if safe {
                ("controller silent: the plant holds its safe torque", "WARN")
            } else {
                ("controller answering again", "INFO")
            };
            self.event(s, text, level)?;
        }
        if s.round_trip_ns > 0 {
            let us = f64::from(s.round_trip_ns) * 1e-3;
            let bin = BINS_US.iter().position(|edge| us <= *edge).unwrap_or(BINS_US.len() - 1);
            self.histogram[bin] += 1;
        }
        self.add_row(s);
        Ok(())
    }

    /// Every sample (full rate), or into its display bucket.
    fn add_row(&mut self, s: &SensorSample) {
        let values = channels(s, self.cfg.spring_stiffness_n_per_m, self.last_demand);
        if self.cfg.full_rate {
            self.columns.ticks.push(s.seq as i64);
            self.columns.times.push(s.sim_time_s);
            for (i, v) in values.iter().enumerate() {
                self.columns.values[i].push(*v);
            }
            return;
        }
        match &mut self.bucket {
            Some(b) if s.sim_time_s < b.until => {
                for ((lo, hi), v) in b.min.iter_mut().zip(b.max.iter_mut()).zip(values) {
                    *lo = lo.min(v);
                    *hi = hi.max(v);
                }
                b.samples += 1;
            }
            _ => {
                if let Some(b) = self.bucket.take() {
                    close_bucket(&mut self.columns, &b, &mut self.summary);
                }
                let bucket_s = 1.0 / self.cfg.display_hz.max(1e-3);
                let start = (s.sim_time_s / bucket_s).floor() * bucket_s;
                self.bucket = Some(Bucket {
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

    /// Every `--flush-ms` (and at the end of a run): the collected rows become chunks to send,
    /// with an event for the misses; every second the histogram.
    fn flush_if_due(&mut self, ended: bool) -> Result<()> {
        if self.last_flush.elapsed() >= Duration::from_millis(self.cfg.flush_ms) || ended {
            if self.misses_in_flush > 0
                && let Some(&(tick, time, _)) = self.misses.last()
            {
                self.rec.set_time_sequence("tick", tick);
                self.rec.set_duration_secs("sim_time", time);
                let text = format!("{} deadline misses (last at tick {tick})", self.misses_in_flush);
                self.rec.log(entity::EVENTS, &rerun::TextLog::new(text).with_level("WARN"))?;
                self.misses_in_flush = 0;
            }
            self.summary.rows_logged += self.columns.take(&mut self.batches, &mut self.misses);
            self.last_flush = Instant::now();
        }
        if self.last_histogram.elapsed() >= Duration::from_secs(1) || ended {
            log_histogram(self.rec, &self.histogram, self.samples.last())?;
            self.last_histogram = Instant::now();
        }
        if !self.announced
            && let Some(seq) = self.samples.last()
        {
            println!("viz: receiving samples (tick {seq})");
            self.announced = true;
        }
        Ok(())
    }

    /// Sleeps into the next gap: at once if work is left, else after the poll interval.
    fn sleep_into_next_gap(&mut self, behind: bool) {
        let done = clock::now_ns();
        self.summary.longest_wake_us = self.summary.longest_wake_us.max(done.saturating_sub(self.woke) as f64 * 1e-3);
        if self.work_until.is_some_and(|end| done > end) {
            self.summary.overran_wakes += 1;
        }
        let after_ns = if behind || !self.batches.is_empty() { 0 } else { self.cfg.poll_ms * 1_000_000 };
        match self.gap.next(clock::now_ns(), after_ns) {
            Some((start, end)) => {
                clock::sleep_until_ns(start);
                self.woke = clock::now_ns();
                if self.woke + Gap::MIN_NS / 2 < end {
                    self.summary.gap_wakes += 1;
                } else {
                    self.summary.late_wakes += 1;
                }
                self.work_until = Some(end);
            }
            None => {
                clock::sleep_until_ns(clock::now_ns() + after_ns.max(1_000_000));
                self.woke = clock::now_ns();
                self.summary.ungapped_wakes += 1;
                self.work_until = None;
            }
        }
    }

    /// Sends what is left and the last histogram and summary line.
    fn finish(mut self) -> Result<VizSummary> {
        if let Some(b) = self.bucket.take() {
            close_bucket(&mut self.columns, &b, &mut self.summary);
        }
        self.summary.rows_logged += self.columns.take(&mut self.batches, &mut self.misses);
        for batch in self.batches {
            batch.send(self.rec)?;
        }
        log_histogram(self.rec, &self.histogram, self.samples.last())?;
        self.rec.log(entity::EVENTS, &rerun::TextLog::new(self.summary.line()))?;
        Ok(self.summary)
    }
}
