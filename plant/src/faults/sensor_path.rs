//! The injected sensor path: each channel's reading between the model and the sample sent, in
//! the order of a real sensor chain (delay, bias and drift, noise, saturation, quantisation,
//! then stuck-at or a dropout). Preallocated and seeded.

use bridge::Channels;
use bridge::summary::SensorFaultCounts;

use super::Window;
use super::file::SensorFaults;
use crate::random::Random;

/// A uniform quantiser: `levels` codes of `lsb` from `min`, rounding to the nearest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Quantiser {
    pub min: f64,
    pub lsb: f64,
    pub top_code: f64,
}

impl Quantiser {
    /// `bits` over [min, max].
    pub fn new(bits: u32, [min, max]: [f64; 2]) -> Self {
        let levels = 2f64.powi(bits as i32);
        Self { min, lsb: (max - min) / levels, top_code: levels - 1.0 }
    }

    #[inline]
    fn apply(&self, y: f64) -> f64 {
        let code = ((y - self.min) / self.lsb).round().clamp(0.0, self.top_code);
        self.min + code * self.lsb
    }
}

/// One channel's faults and its delay line.
#[derive(Clone)]
struct ChannelPath {
    index: usize,
    cfg: SensorFaults,
    window: Window,
    quantiser: Option<Quantiser>,
    /// The last `delay + 1` true readings, newest at `head`.
    ring: Box<[f64]>,
    head: usize,
    primed: bool,
    counts: SensorFaultCounts,
}

impl ChannelPath {
    #[inline]
    fn apply(&mut self, v: &mut [f64; 8], t: f64, rng: &mut Random) {
        let x = v[self.index];
        let delayed = self.delayed(x);
        if !self.window.contains(t) {
            return;
        }
        self.counts.samples += 1;
        let cfg = &self.cfg;
        let mut y = delayed + cfg.bias + cfg.drift_per_s * (t - cfg.start_s);
        if cfg.noise > 0.0 {
            y += cfg.noise * rng.gaussian();
        }
        if let Some([lo, hi]) = cfg.saturation {
            self.counts.saturated += u64::from(!(lo..=hi).contains(&y));
            y = y.clamp(lo, hi);
        }
        if let Some(q) = &self.quantiser {
            y = q.apply(y);
        }
        if let Some(stuck) = cfg.stuck_at {
            y = stuck;
            self.counts.stuck += 1;
        } else if rng.chance(cfg.dropout) {
            y = 0.0;
            self.counts.dropouts += 1;
        }
        v[self.index] = y;
    }

    /// Pushes the true reading, returns the one `delay` ticks old (the first reading until
    /// there are that many).
    #[inline]
    fn delayed(&mut self, x: f64) -> f64 {
        let n = self.ring.len();
        if n == 1 {
            return x;
        }
        if !self.primed {
            self.ring.fill(x);
            self.primed = true;
        }
        self.head = (self.head + 1) % n;
        self.ring[self.head] = x;
        self.ring[(self.head + 1) % n]
    }
}

/// The sensor path's faults: the channels that have any, and their generator.
#[derive(Clone)]
pub(super) struct SensorPath {
    channels: Vec<ChannelPath>,
    rng: Random,
}

impl SensorPath {
    /// `channels`: (index in `Channels::NAMES`, faults, quantiser) for each channel with faults.
    pub fn new(channels: Vec<(usize, SensorFaults, Option<Quantiser>)>, rate_hz: f64, seed: u64) -> Self {
        let channels = channels
            .into_iter()
            .map(|(index, cfg, quantiser)| ChannelPath {
                index,
                window: Window::new(cfg.start_s, cfg.stop_s),
                ring: vec![0.0; cfg.delay_ticks(rate_hz) as usize + 1].into_boxed_slice(),
                cfg,
                quantiser,
                head: 0,
                primed: false,
                counts: SensorFaultCounts {
                    channel: Channels::NAMES[index].to_string(),
                    ..SensorFaultCounts::default()
                },
            })
            .collect();
        Self { channels, rng: Random::new(seed) }
    }

    /// The channels whose faults are in their window at simulated time `t`: bit i for
    /// `Channels::NAMES[i]`.
    #[inline]
    pub fn windows_open(&self, t: f64) -> u32 {
        self.channels.iter().filter(|c| c.window.contains(t)).fold(0, |m, c| m | 1 << c.index)
    }

    /// The readings of a sample at simulated time `t`, with the faults applied.
    #[inline]
    pub fn apply(&mut self, channels: &Channels, t: f64) -> Channels {
        let mut v = channels.as_array();
        for c in &mut self.channels {
            c.apply(&mut v, t, &mut self.rng);
        }
        Channels::from_array(v)
    }

    /// Each channel's counts.
    pub fn counts(&self) -> Vec<SensorFaultCounts> {
        self.channels.iter().map(|c| c.counts.clone()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(cfg: SensorFaults, quantiser: Option<Quantiser>) -> SensorPath {
        SensorPath::new(vec![(0, cfg, quantiser)], 10_000.0, 3)
    }

    fn force(n: f64) -> Channels {
        Channels { load_cell_force_n: n, p1_pa: 1e5, ..Channels::default() }
    }

    #[test]
    fn the_chain_delays_offsets_clips_and_quantises_in_order() {
        let cfg = SensorFaults {
            delay_ticks: Some(2),
            bias: 5.0,
            saturation: Some([-100.0, 100.0]),
            ..SensorFaults::default()
        };
        let mut p = path(cfg, Some(Quantiser::new(4, [-160.0, 160.0]))); // 20 N steps
        let readings = [0.0, 0.0, 500.0, 33.0, 0.0, 0.0];
        let out: Vec<f64> = readings.iter().map(|&x| p.apply(&force(x), 0.0).load_cell_force_n).collect();
        // Two ticks late (the first reading until then), +5, clipped at 100, to 20 N steps.
        assert_eq!(out, [0.0, 0.0, 0.0, 0.0, 100.0, 40.0]);
        assert_eq!(p.apply(&force(0.0), 0.0).p1_pa, 1e5, "other channels untouched");
        assert_eq!(p.counts()[0].saturated, 1);
    }

    #[test]
    fn quantisation_rounds_to_the_nearest_code_within_the_range() {
        let q = Quantiser::new(12, [-25e3, 25e3]);
        assert!((q.lsb - 12.207).abs() < 1e-3);
        assert_eq!(q.apply(0.0), 0.0);
        assert_eq!(q.apply(7.0), q.lsb);
        assert_eq!(q.apply(1e6), -25e3 + 4095.0 * q.lsb);
        assert_eq!(q.apply(-1e6), -25e3);
    }

    #[test]
    fn stuck_dropout_and_window() {
        let mut p = path(
            SensorFaults { stuck_at: Some(7.0), start_s: 1.0, stop_s: Some(2.0), ..SensorFaults::default() },
            None,
        );
        let read = |p: &mut SensorPath, t| p.apply(&force(5.0), t).load_cell_force_n;
        assert_eq!([read(&mut p, 0.5), read(&mut p, 1.5), read(&mut p, 2.5)], [5.0, 7.0, 5.0]);
        let mut p = path(SensorFaults { dropout: 0.25, ..SensorFaults::default() }, None);
        let zeros = (0..40_000).filter(|_| read(&mut p, 0.0) == 0.0).count();
        assert!((9_400..10_600).contains(&zeros), "{zeros}");
        assert_eq!(p.counts()[0].dropouts, zeros as u64);
    }
}
