//! Baselines for `hil stress`: the plant's paced loop without the plant, over bare iceoryx2
//! publish-subscribe ([`iceoryx2`]) and over raw shared memory ([`raw`]), with the same payloads.
//! What the bridge adds is the difference between its figures and these, measured in the same
//! run. This is the one place outside `bridge` that touches iceoryx2: on purpose, as a baseline.
//!
//! The pinger keeps the plant's schedule: sample k is released at t_k = t_0 + k·T and its answer
//! is due at t_{k+1}; the round trip is measured from t_k to the answer, stamped once received
//! (as the plant stamps its commands, so that both measure the same thing). The ponger answers
//! every sample at once. Both spin. [`ping_back_to_back`] is lock-step's ceiling: no schedule,
//! each sample sent as soon as the last answer came.

pub mod iceoryx2;
pub mod raw;

use anyhow::{Result, bail};
use bridge::clock;
use bridge::sample::{Command, SensorSample, command_flags, sensor_flags};
use bridge::summary::Percentiles;
use bridge_runtime::latency::LatencyHistogram;
use clap::ValueEnum;
use serde::{Deserialize, Serialize};

/// A stress baseline's transport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Transport {
    /// Bare iceoryx2 publish-subscribe.
    Iceoryx2,
    /// Raw shared memory.
    Raw,
}

/// The pinger's side of a transport.
pub trait PingSide {
    /// Sends a sample.
    fn send(&mut self, s: &SensorSample) -> Result<()>;
    /// The next answer, if any.
    fn receive(&mut self) -> Result<Option<Command>>;
}

/// The ponger's side of a transport.
pub trait PongSide {
    /// The next sample, if any.
    fn receive(&mut self) -> Result<Option<SensorSample>>;
    /// Sends an answer.
    fn send(&mut self, c: &Command) -> Result<()>;
}

/// What a paced ping-pong measured.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PingReport {
    /// Ticks.
    pub cycles: u64,
    /// Ticks whose answer was not back in time.
    pub misses: u64,
    /// Answers that came after their deadline.
    pub late: u64,
    /// Round trip from the scheduled tick time to the answer's arrival, ns.
    pub round_trip: Percentiles,
}

/// Sends handshake samples until the ponger answers one.
fn handshake(side: &mut impl PingSide, timeout_ns: u64) -> Result<()> {
    let hello = SensorSample { flags: sensor_flags::HANDSHAKE, ..SensorSample::default() };
    let give_up = clock::now_ns() + timeout_ns;
    loop {
        if clock::now_ns() > give_up {
            bail!("ping handshake: no ponger answered");
        }
        side.send(&hello)?;
        let until = clock::now_ns() + 1_000_000;
        while clock::now_ns() < until {
            while let Some(c) = side.receive()? {
                if c.flags & command_flags::HANDSHAKE != 0 {
                    return Ok(());
                }
            }
        }
    }
}

/// The lock-step ceiling: `steps` back-to-back round trips (each sample sent as soon as the
/// last answer came, no schedule), after a handshake; returns round trips per second.
pub fn ping_back_to_back(side: &mut impl PingSide, steps: u64, timeout_ns: u64) -> Result<f64> {
    handshake(side, timeout_ns)?;
    let start = clock::now_ns();
    for k in 0..steps {
        side.send(&SensorSample { seq: k, tick_time_ns: clock::now_ns(), ..SensorSample::default() })?;
        let give_up = clock::now_ns() + timeout_ns;
        loop {
            match side.receive()? {
                Some(c) if c.flags & command_flags::HANDSHAKE == 0 && c.answers_seq == k => break,
                Some(_) => {}
                None if clock::now_ns() > give_up => bail!("back-to-back ping: no answer to {k}"),
                None => std::hint::spin_loop(),
            }
        }
    }
    let elapsed_ns = clock::now_ns() - start;
    side.send(&SensorSample { seq: steps, flags: sensor_flags::END_OF_RUN, ..SensorSample::default() })?;
    Ok(steps as f64 / (elapsed_ns.max(1) as f64 * 1e-9))
}

/// Runs the paced pinger for `ticks` ticks at `rate_hz`, after a handshake with the ponger.
pub fn ping(side: &mut impl PingSide, rate_hz: f64, ticks: u64, timeout_ns: u64) -> Result<PingReport> {
    handshake(side, timeout_ns)?;
    let period = (1e9 / rate_hz).round() as u64;
    let t0 = clock::now_ns() + 1_000_000;
    let mut report = PingReport::default();
    let mut rtt = LatencyHistogram::new();
    for k in 0..=ticks {
        let t_k = t0 + k * period;
        let mut answered = k == 0;
        loop {
            let now = clock::now_ns();
            while let Some(c) = side.receive()? {
                if c.flags & command_flags::HANDSHAKE != 0 || c.answers_seq >= k {
                    continue;
                }
                // Stamped once received, as the plant stamps its commands.
                let arrived = clock::now_ns();
                rtt.record(arrived.saturating_sub(t0 + c.answers_seq * period));
                if c.answers_seq + 1 == k && arrived <= t_k && !answered {
                    answered = true;
                } else {
                    report.late += 1;
                }
            }
            if now >= t_k {
                break;
            }
            std::hint::spin_loop();
        }
        if k > 0 && !answered {
            report.misses += 1;
        }
        if k < ticks {
            side.send(&SensorSample {
                seq: k,
                tick_time_ns: t_k,
                send_time_ns: clock::now_ns(),
                ..SensorSample::default()
            })?;
        }
    }
    side.send(&SensorSample { seq: ticks, flags: sensor_flags::END_OF_RUN, ..SensorSample::default() })?;
    report.cycles = ticks;
    report.round_trip = rtt.percentiles();
    Ok(report)
}

/// Answers every sample at once until the pinger's end of run; returns the answers sent.
pub fn pong(side: &mut impl PongSide, timeout_ns: u64) -> Result<u64> {
    let give_up = clock::now_ns() + timeout_ns;
    let mut answered = 0;
    let mut started = false;
    loop {
        while let Some(s) = side.receive()? {
            if s.flags & sensor_flags::END_OF_RUN != 0 {
                return Ok(answered);
            }
            if s.flags & sensor_flags::HANDSHAKE != 0 {
                side.send(&Command { flags: command_flags::HANDSHAKE, ..Command::default() })?;
                started = true;
                continue;
            }
            side.send(&Command { answers_seq: s.seq, seq: answered, ..Command::default() })?;
            answered += 1;
        }
        if !started && clock::now_ns() > give_up {
            bail!("pong: no pinger came");
        }
        std::hint::spin_loop();
    }
}

/// Burns one CPU for `seconds` (the competing load of `hil stress --load cpu`).
pub fn burn(seconds: f64) {
    let end = clock::now_ns() + (seconds * 1e9) as u64;
    let mut x = 1u64;
    while clock::now_ns() < end {
        for _ in 0..1000 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
    }
}
