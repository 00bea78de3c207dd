//! The injected command path: between the command that came on time and the drive. A delay line
//! of whole ticks (preallocated: one slot per tick of the longest delay), random and burst drops,
//! duplicated and reordered delivery, all seeded.

use bridge::sample::Command;
use bridge::summary::CommandFaultCounts;
use bridge_runtime::latency::LatencyHistogram;

use super::file::{CommandFaults, Distribution, Missing};
use super::{Window, missing_name};
use crate::random::Random;

/// One tick's delivery: the command the drive gets at `tick`, and whether it came late (a copy
/// or a reordered command, which arrives after the others of its tick and wins).
#[derive(Clone, Copy, Default)]
struct Slot {
    tick: u64,
    filled: bool,
    late: bool,
    cmd: Command,
}

/// The command path's faults and state.
#[derive(Clone)]
pub struct CommandPath {
    cfg: CommandFaults,
    window: Window,
    rate_hz: f64,
    period_ns: u64,
    fixed_ticks: u64,
    max_ticks: u64,
    slots: Box<[Slot]>,
    rng: Random,
    in_burst: bool,
    counts: CommandFaultCounts,
    /// The number of the last command dropped, until [`CommandPath::take_dropped`].
    dropped: Option<u64>,
}

impl CommandPath {
    /// The path `cfg` asks for at `rate_hz`, its random draws from `seed`.
    pub fn new(cfg: &CommandFaults, rate_hz: f64, seed: u64) -> Self {
        let fixed_ticks = cfg.fixed_delay_ticks(rate_hz);
        let max_ticks = fixed_ticks + (cfg.max_jitter_s() * rate_hz).ceil() as u64;
        // A copy or a reordered command goes one tick further than the longest delay.
        let slots = vec![Slot::default(); max_ticks as usize + 2].into_boxed_slice();
        let counts = CommandFaultCounts {
            delay_ticks: fixed_ticks,
            missing: missing_name(cfg.missing).to_string(),
            ..CommandFaultCounts::default()
        };
        Self {
            window: Window::new(cfg.start_s, cfg.stop_s),
            cfg: cfg.clone(),
            rate_hz,
            period_ns: (1e9 / rate_hz).round() as u64,
            fixed_ticks,
            max_ticks,
            slots,
            rng: Random::new(seed),
            in_burst: false,
            counts,
            dropped: None,
        }
    }

    /// What the drive does at a tick with no new command.
    pub fn missing(&self) -> Missing {
        self.cfg.missing
    }

    /// At tick k (simulated time `t`): the command that came on time for it (if any) enters the
    /// path; returns what reaches the drive at this tick. Each injected delay goes to `delays`.
    #[inline]
    pub fn pass(
        &mut self,
        k: u64,
        arriving: Option<Command>,
        t: f64,
        delays: &mut LatencyHistogram,
    ) -> Option<Command> {
        if let Some(c) = arriving {
            self.counts.entered += 1;
            if self.window.contains(t) {
                self.inject(k, c, delays);
            } else {
                self.put(k, c, false);
            }
        }
        self.take(k)
    }

    fn inject(&mut self, k: u64, c: Command, delays: &mut LatencyHistogram) {
        if self.lost() {
            self.dropped = Some(c.seq);
            return;
        }
        let d = self.draw_delay_ticks();
        delays.record(d * self.period_ns);
        if self.rng.chance(self.cfg.reorder) {
            self.counts.reordered += 1;
            self.put(k + d + 1, c, true);
            return;
        }
        self.put(k + d, c, false);
        if self.rng.chance(self.cfg.duplicate) {
            self.counts.duplicated += 1;
            self.put(k + d + 1, c, true);
        }
    }

    /// Whether this command is dropped: the Gilbert-Elliott state moves first (a burst starts
    /// with probability `burst_enter`, ends with `burst_exit`), then the loss is drawn in it.
    fn lost(&mut self) -> bool {
        if self.cfg.burst_enter > 0.0 {
            if self.in_burst {
                self.in_burst = !self.rng.chance(self.cfg.burst_exit);
            } else if self.rng.chance(self.cfg.burst_enter) {
                self.in_burst = true;
                self.counts.bursts += 1;
            }
        }
        if self.in_burst {
            let lost = self.rng.chance(self.cfg.burst_loss);
            self.counts.burst_dropped += u64::from(lost);
            return lost;
        }
        let lost = self.rng.chance(self.cfg.drop);
        self.counts.dropped += u64::from(lost);
        lost
    }

    /// The delay of one command, ticks: the fixed delay and the jitter drawn, rounded to the
    /// nearest tick, within the delay line.
    fn draw_delay_ticks(&mut self) -> u64 {
        let base_s = self.fixed_ticks as f64 / self.rate_hz;
        let jitter_s = if !self.cfg.jitter_table.is_empty() {
            inverse_cdf(&self.cfg.jitter_table, self.rng.uniform())
        } else if self.cfg.jitter_ms == 0.0 {
            0.0
        } else {
            match self.cfg.jitter_distribution {
                Distribution::Uniform => self.rng.uniform() * self.cfg.jitter_ms * 1e-3,
                Distribution::Normal => self.rng.gaussian() * self.cfg.jitter_ms * 1e-3,
            }
        };
        let ticks = ((base_s + jitter_s) * self.rate_hz).round().max(0.0) as u64;
        ticks.min(self.max_ticks)
    }

    /// Puts `c` into tick j's slot: of two commands for one tick, the one that came late wins,
    /// else the newer; the other is superseded.
    fn put(&mut self, j: u64, c: Command, late: bool) {
        let n = self.slots.len() as u64;
        let slot = &mut self.slots[(j % n) as usize];
        if slot.filled && slot.tick == j {
            self.counts.superseded += 1;
            if (late, c.seq) < (slot.late, slot.cmd.seq) {
                return;
            }
        }
        *slot = Slot { tick: j, filled: true, late, cmd: c };
    }

    fn take(&mut self, k: u64) -> Option<Command> {
        let n = self.slots.len() as u64;
        let slot = &mut self.slots[(k % n) as usize];
        if slot.filled && slot.tick == k {
            slot.filled = false;
            self.counts.delivered += 1;
            Some(slot.cmd)
        } else {
            self.counts.empty_ticks += 1;
            None
        }
    }

    /// Whether simulated time `t` is in the faults' window.
    #[inline]
    pub fn window_open(&self, t: f64) -> bool {
        self.window.contains(t)
    }

    /// The number of the command dropped since the last call, if one was.
    #[inline]
    pub fn take_dropped(&mut self) -> Option<u64> {
        self.dropped.take()
    }

    /// The counts, with what is still in flight.
    pub fn counts(&self) -> CommandFaultCounts {
        let in_flight = self.slots.iter().filter(|s| s.filled).count() as u64;
        CommandFaultCounts { in_flight, ..self.counts.clone() }
    }
}

/// The value at cumulative fraction `u` of a (value, fraction) table, linear between rows.
fn inverse_cdf(table: &[(f64, f64)], u: f64) -> f64 {
    let i = table.partition_point(|&(_, q)| q < u);
    match (i.checked_sub(1).map(|j| table[j]), table.get(i)) {
        (Some((v0, q0)), Some(&(v1, q1))) if q1 > q0 => v0 + (v1 - v0) * (u - q0) / (q1 - q0),
        (_, Some(&(v, _))) => v,
        (Some((v, _)), None) => v,
        (None, None) => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(seq: u64) -> Command {
        Command { seq, answers_seq: seq, torque_demand_nm: seq as f64, ..Command::default() }
    }

    /// Runs `ticks` ticks with one command arriving at each (its number the tick's), returns the
    /// numbers the drive got (None: nothing new).
    fn drive(cfg: &CommandFaults, ticks: u64) -> (Vec<Option<u64>>, CommandFaultCounts) {
        let mut path = CommandPath::new(cfg, 10_000.0, 7);
        let mut h = LatencyHistogram::new();
        let got = (1..=ticks).map(|k| path.pass(k, Some(command(k)), 0.0, &mut h).map(|c| c.seq)).collect();
        (got, path.counts())
    }

    #[test]
    fn a_fixed_delay_shifts_every_command_by_its_ticks() {
        let cfg = CommandFaults { delay_ms: 0.3, ..CommandFaults::default() }; // 3 ticks at 10 kHz
        let (got, c) = drive(&cfg, 6);
        assert_eq!(got, [None, None, None, Some(1), Some(2), Some(3)]);
        assert_eq!((c.delivered, c.in_flight, c.empty_ticks), (3, 3, 3));
        assert!(c.balanced());
    }

    #[test]
    fn reordered_and_duplicated_commands_arrive_late_and_win_their_tick() {
        let cfg = CommandFaults { reorder: 1.0, ..CommandFaults::default() };
        let (got, c) = drive(&cfg, 4);
        // Each command lands a tick late: the drive is a tick behind.
        assert_eq!(got, [None, Some(1), Some(2), Some(3)]);
        assert_eq!((c.reordered, c.superseded, c.in_flight), (4, 0, 1));
        assert!(c.balanced());
        // One reordered among others: it arrives after the next command and wins its tick.
        let mut path = CommandPath::new(&CommandFaults::default(), 10_000.0, 7);
        let mut h = LatencyHistogram::new();
        path.cfg.reorder = 1.0;
        assert_eq!(path.pass(1, Some(command(1)), 0.0, &mut h), None);
        path.cfg.reorder = 0.0;
        assert_eq!(path.pass(2, Some(command(2)), 0.0, &mut h).map(|c| c.seq), Some(1));
        assert_eq!(path.pass(3, Some(command(3)), 0.0, &mut h).map(|c| c.seq), Some(3));
        assert_eq!(path.counts().superseded, 1);
        let cfg = CommandFaults { duplicate: 1.0, ..CommandFaults::default() };
        let (got, c) = drive(&cfg, 3);
        assert_eq!(got, [Some(1), Some(1), Some(2)]);
        assert_eq!((c.duplicated, c.superseded, c.in_flight), (3, 2, 1));
        assert!(c.balanced());
    }

    #[test]
    fn drops_and_bursts_are_counted_apart() {
        let cfg = CommandFaults { drop: 0.1, burst_enter: 0.01, burst_exit: 0.2, ..CommandFaults::default() };
        let (got, c) = drive(&cfg, 100_000);
        let empty = got.iter().filter(|g| g.is_none()).count() as u64;
        assert_eq!(empty, c.dropped + c.burst_dropped);
        assert_eq!(empty, c.empty_ticks);
        // The good state's drops near 10 % of its commands; bursts of mean length 5.
        let in_bursts = c.burst_dropped as f64 / c.bursts as f64;
        assert!((4.0..6.0).contains(&in_bursts), "{in_bursts}");
        assert!(c.balanced());
    }

    #[test]
    fn jitter_stays_within_the_delay_line_and_follows_its_table() {
        let table = vec![(0.0, 0.0), (0.0005, 0.5), (0.001, 1.0)];
        assert_eq!(inverse_cdf(&table, 0.25), 0.00025);
        assert_eq!(inverse_cdf(&table, 1.0), 0.001);
        let cfg = CommandFaults { delay_ms: 1.0, jitter_table: table, ..CommandFaults::default() };
        let mut path = CommandPath::new(&cfg, 10_000.0, 1);
        let mut h = LatencyHistogram::new();
        for k in 1..10_000 {
            path.pass(k, Some(command(k)), 0.0, &mut h);
        }
        let p = h.percentiles();
        // Within the histogram's 3 significant digits.
        assert!(p.min >= 999_000 && p.max <= 2_001_000, "{p:?}");
        assert!((1_400_000..=1_600_000).contains(&p.p50), "{p:?}");
        assert!(path.counts().balanced());
    }
}
