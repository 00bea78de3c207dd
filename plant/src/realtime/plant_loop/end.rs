//! The loop's end: the drain of the last answer, the end-of-run marker, and the run's files and
//! summary.

use bridge::clock;
use bridge::sample::{SensorSample, sensor_flags};
use bridge::summary::PlantSummary;

use super::super::recorder::Event;
use super::super::{RunError, RunFailure};
use super::PlantLoop;

impl PlantLoop<'_> {
    /// After the last tick: the answer to the last sample is due at t_k too; when it misses, the
    /// controller's late answer is waited for (so that every command it sends is received and
    /// accounted); then the end-of-run marker goes out.
    pub fn drain(&mut self) -> Result<(), RunError> {
        // The loop's wall time ends here: the drain's grace is not a tick.
        self.loop_end_ns = Some(clock::now_ns());
        let k = self.k;
        if k > 0 {
            let deadline = if self.cfg.lockstep {
                clock::now_ns() + self.cfg.lockstep_timeout_ns
            } else {
                self.intake.books.schedule.tick(k)
            };
            self.intake.wait(Some(k - 1), deadline, k, true)?;
            if self.intake.books.pending.take().is_some() {
                self.intake.books.accounts.on_time += 1;
            } else {
                self.intake.books.accounts.misses += 1;
                // Asked to stop: the grace is short, so that the process ends within 100 ms.
                let drain_ns = if bridge::signal::termination_requested() { 50_000_000 } else { self.cfg.drain_ns };
                let grace = clock::now_ns() + drain_ns;
                while clock::now_ns() < grace
                    && self.intake.books.accounts.highest_answer < Some(k - 1)
                    && self.intake.end.controller_present()
                {
                    self.intake.poll(None, 0, k, false)?;
                    std::hint::spin_loop();
                }
            }
        }
        self.end_of_run()
    }

    /// Closes an open outage and publishes the end-of-run marker (its `seq` is the number of
    /// samples of the run).
    pub fn end_of_run(&mut self) -> Result<(), RunError> {
        let k = self.k;
        if let Some(start) = self.outage_start.take() {
            self.intake.books.accounts.close_outage(start, k);
        }
        self.note(Event::RunEnded);
        if k > 0 {
            let now = clock::now_ns();
            let marker = SensorSample {
                seq: k,
                tick_time_ns: now,
                send_time_ns: now,
                sim_time_s: self.plant.time_s(),
                flags: sensor_flags::END_OF_RUN,
                ..SensorSample::default()
            };
            self.intake.end.publish(&marker)?;
        }
        Ok(())
    }

    /// Stops the watchdog, writes the run's files and returns its summary (with it, if a file
    /// could not be written).
    pub fn finish(mut self, mut notes: Vec<String>) -> Result<PlantSummary, Box<RunFailure>> {
        self.intake.books.record_latencies();
        let loop_end = self.loop_end_ns.unwrap_or_else(clock::now_ns);
        let controller_deaths = self.watchdog.finish().unwrap_or_else(|note| {
            notes.push(note);
            0
        });
        let cfg = self.cfg;
        let accounts = &self.intake.books.accounts;
        let schedule = self.intake.books.schedule;
        let duration_s = loop_end.saturating_sub(self.loop_start_ns) as f64 * 1e-9;
        let force = self.meter.force_summary(self.params.flex_plate.stiffness_n_per_m);
        let mut summary = super::super::summary(cfg, self.plant.time_s(), accounts, self.k, duration_s, notes);
        summary.force = force;
        summary.channels_digest = format!("{:016x}", self.digest.0);
        summary.controller_deaths = controller_deaths;
        summary.transport = self.transport.to_string();
        summary.legs_left_out = accounts.legs_left_out;
        summary.periods_recorded = self.meter.log.len() as u64;
        summary.periods_dropped = self.meter.dropped;
        summary.timeline = self.changes.take();
        summary.parameter_changes = self.tuning.changes(self.knobs.specs());
        summary.parameter_changes_not_listed = self.tuning.not_listed;
        summary.parameter_requests_refused = self.tuning.refused;
        summary.parameter_replies_lost = self.tuning.replies_lost;
        if let Some(f) = &self.faults {
            summary.samples_withheld = f.withheld();
            summary.samples_sent = self.k - f.withheld();
            summary.faults = Some(f.summary());
        }
        if !cfg.lockstep {
            // The schedule moved on by every stall's skipped slots.
            summary.first_tick_ns = Some(schedule.t0 - accounts.stalled_ticks * schedule.period);
            summary.stall_log.clone_from(&accounts.stall_log);
            summary.period_ns = Some(schedule.period);
        }
        if let (Some(recording), Some(tap)) = (self.recording.take(), self.intake.tap.take()) {
            let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
            summary.recording = Some(recording.finish(tap, json));
        }
        match self.write_files() {
            Ok(()) => Ok(summary),
            Err(e) => Err(RunFailure::new(e.into(), summary)),
        }
    }

    /// The histograms, the periods and the tick log, into the run folder.
    fn write_files(&self) -> Result<(), bridge_runtime::files::FileError> {
        let Some(dir) = &self.cfg.out_dir else { return Ok(()) };
        bridge_runtime::latency::write_hgrm_files(dir, &self.intake.books.accounts.histograms.files())?;
        bridge_runtime::periods::PeriodRecord::write_csv(
            &dir.join(bridge_runtime::periods::PeriodRecord::FILE),
            &self.meter.log,
        )?;
        if self.cfg.tick_log {
            self.tick_log.write(dir, self.k, self.intake.books.schedule.period)?;
        }
        Ok(())
    }
}
