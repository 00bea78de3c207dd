//! The plant's accounts of one run: every tick and every command in its bucket, the latency
//! histograms, and the times of the samples sent (for the answers' round trips). All of it is
//! allocated before the loop starts.

use bridge_runtime::latency::LatencyHistogram;
use bridge_runtime::sequence::SequenceTracker;

/// Per-sample times kept for the answers, by sequence number modulo this.
pub(super) const RING: usize = 4096;
/// Stalls logged with their ticks (the rest are counted only).
pub(super) const STALL_LOG: usize = 4096;

/// The loop's accounting, all preallocated.
pub(super) struct Accounts {
    pub commands_received: u64,
    pub on_time: u64,
    pub misses: u64,
    pub late: u64,
    pub rejected: u64,
    /// Commands whose number repeated the last one's (never applied twice).
    pub duplicates: u64,
    /// Commands numbered below the one before (a new controller counting from 0, or a replay).
    pub command_restarts: u64,
    pub lost: u64,
    pub undelivered: u64,
    pub safe_ticks: u64,
    pub saturated_ticks: u64,
    /// The largest |torque| applied, N·m.
    pub peak_torque_nm: f64,
    /// Ticks outside the model's envelope (flagged `OUT_OF_ENVELOPE`).
    pub envelope_ticks: u64,
    /// Stalls of the plant's own process, and the tick slots they skipped.
    pub stalls: u64,
    pub stalled_ticks: u64,
    /// The first [`STALL_LOG`] stalls: the tick after each, and the slots it skipped.
    pub stall_log: Vec<[u64; 2]>,
    pub outages: u64,
    pub broken_ticks: u64,
    pub longest_outage_ticks: u64,
    /// The command numbers seen.
    pub commands: SequenceTracker,
    /// The highest `answers_seq` of a sample sent (even if the command was refused): the drain
    /// waits for the last sample's.
    pub highest_answer: Option<u64>,
    /// Flags to raise on the next sample (late or rejected commands seen since the last one).
    pub carry_flags: u32,
    /// Round trip of the last on-time answer, ns (carried in the sample that applies it).
    pub last_on_time_round_trip_ns: u64,
    /// Answers whose one-way legs were left out: the controller's stamps are not on this
    /// machine's clock (another host's, or none).
    pub legs_left_out: u64,
    pub tick_times: Box<[u64; RING]>,
    pub send_times: Box<[u64; RING]>,
    pub histograms: PlantHistograms,
}

/// The plant's latency histograms (their percentiles go to the summary's `latency_ns`).
pub(super) struct PlantHistograms {
    pub round_trip: LatencyHistogram,
    pub wake_lateness: LatencyHistogram,
    pub step: LatencyHistogram,
    pub sensor_leg: LatencyHistogram,
    pub command_leg: LatencyHistogram,
    pub controller_compute: LatencyHistogram,
    /// The delay the injected faults added to each command (not part of the round trip).
    pub injected_delay: LatencyHistogram,
}

/// A command's latencies, ns: its round trip and, where the controller's stamps allow, its
/// legs (sensor leg, controller compute, command leg).
#[derive(Debug, Clone, Copy)]
pub(super) struct Latencies {
    pub round_trip: u64,
    pub legs: Option<[u64; 3]>,
}

impl PlantHistograms {
    /// Records a command's latencies.
    #[inline]
    pub fn record(&mut self, l: Latencies) {
        self.round_trip.record(l.round_trip);
        if let Some([sensor, compute, command]) = l.legs {
            self.sensor_leg.record(sensor);
            self.controller_compute.record(compute);
            self.command_leg.record(command);
        }
    }

    /// Each histogram with its file name in the run folder.
    pub fn files(&self) -> [(&'static str, &LatencyHistogram); 7] {
        [
            ("plant_round_trip.hgrm", &self.round_trip),
            ("plant_wake_lateness.hgrm", &self.wake_lateness),
            ("plant_step.hgrm", &self.step),
            ("plant_sensor_leg.hgrm", &self.sensor_leg),
            ("plant_command_leg.hgrm", &self.command_leg),
            ("plant_controller_compute.hgrm", &self.controller_compute),
            ("plant_injected_delay.hgrm", &self.injected_delay),
        ]
    }

    /// The summary's percentiles.
    pub fn latency(&self) -> bridge::summary::PlantLatency {
        bridge::summary::PlantLatency {
            round_trip: self.round_trip.percentiles(),
            wake_lateness: self.wake_lateness.percentiles(),
            step: self.step.percentiles(),
            sensor_leg: self.sensor_leg.percentiles(),
            command_leg: self.command_leg.percentiles(),
            controller_compute: self.controller_compute.percentiles(),
            injected_delay: self.injected_delay.percentiles(),
        }
    }
}

impl Accounts {
    pub fn new() -> Self {
        Self {
            commands_received: 0,
            on_time: 0,
            misses: 0,
            late: 0,
            rejected: 0,
            duplicates: 0,
            command_restarts: 0,
            lost: 0,
            undelivered: 0,
            safe_ticks: 0,
            saturated_ticks: 0,
            peak_torque_nm: 0.0,
            envelope_ticks: 0,
            stalls: 0,
            stalled_ticks: 0,
            stall_log: Vec::with_capacity(STALL_LOG),
            outages: 0,
            broken_ticks: 0,
            longest_outage_ticks: 0,
            commands: SequenceTracker::new(),
            highest_answer: None,
            carry_flags: 0,
            last_on_time_round_trip_ns: 0,
            legs_left_out: 0,
            tick_times: Box::new([0; RING]),
            send_times: Box::new([0; RING]),
            histograms: PlantHistograms {
                round_trip: LatencyHistogram::new(),
                wake_lateness: LatencyHistogram::new(),
                step: LatencyHistogram::new(),
                sensor_leg: LatencyHistogram::new(),
                command_leg: LatencyHistogram::new(),
                controller_compute: LatencyHistogram::new(),
                injected_delay: LatencyHistogram::new(),
            },
        }
    }

    /// An outage that began at tick `start` ends at tick `end`.
    pub fn close_outage(&mut self, start: u64, end: u64) {
        let ticks = end - start;
        self.broken_ticks += ticks;
        self.longest_outage_ticks = self.longest_outage_ticks.max(ticks);
    }
}
