//! The statistics of `hil stress --viz` and `--record`: a tick log sorted into windows, pooled
//! miss rates, quantiles, ratios of two arms and their bootstrap intervals, the noise floor.

use bridge::summary::Percentiles;
use serde::Serialize;

use super::StressRow;

/// One arm's ticks, window by window: (ticks, misses, on-time round trips in ns).
pub(super) type Windows = Vec<(u64, u64, Vec<u32>)>;

/// Sorts a tick log into windows: `spans` are (viz attached, first counted ns, end ns) on the
/// plant's clock, tick k is due at `first + k·period`. Returns (detached, attached) windows.
pub(super) fn split_ticks(ticks: &[u32], first: u64, period: u64, spans: &[(bool, u64, u64)]) -> (Windows, Windows) {
    let (mut off, mut on): (Windows, Windows) = (Vec::new(), Vec::new());
    for &(attached, from, to) in spans {
        let k0 = (from.saturating_sub(first).div_ceil(period) as usize).min(ticks.len());
        let k1 = ((to.saturating_sub(first) / period) as usize).clamp(k0, ticks.len());
        let counted: Vec<u32> = ticks[k0..k1].iter().copied().filter(|&t| t != plant::realtime::TICK_NONE).collect();
        let misses = counted.iter().filter(|&&t| t == plant::realtime::TICK_MISS).count() as u64;
        let on_time: Vec<u32> = counted.iter().copied().filter(|&t| t != plant::realtime::TICK_MISS).collect();
        let window = (counted.len() as u64, misses, on_time);
        if attached { on.push(window) } else { off.push(window) }
    }
    (off, on)
}

/// Miss rate and on-time round trips of a set of windows.
fn pooled(windows: &[&(u64, u64, Vec<u32>)]) -> (f64, Vec<u32>) {
    let ticks: u64 = windows.iter().map(|w| w.0).sum();
    let misses: u64 = windows.iter().map(|w| w.1).sum();
    let trips: Vec<u32> = windows.iter().flat_map(|w| w.2.iter().copied()).collect();
    (if ticks > 0 { misses as f64 / ticks as f64 } else { f64::NAN }, trips)
}

/// The `q` quantile of `v` (reorders it), ns.
pub(super) fn quantile(v: &mut [u32], q: f64) -> u64 {
    if v.is_empty() {
        return 0;
    }
    let i = ((v.len() as f64 * q) as usize).min(v.len() - 1);
    u64::from(*v.select_nth_unstable(i).1)
}

/// (miss rate a / b, p99 a / b).
pub(super) fn ratios(a: &Windows, b: &Windows) -> (f64, f64) {
    let (ra, mut ta) = pooled(&a.iter().collect::<Vec<_>>());
    let (rb, mut tb) = pooled(&b.iter().collect::<Vec<_>>());
    let r = |x: f64, y: f64| if y > 0.0 { x / y } else { f64::NAN };
    (r(ra, rb), r(quantile(&mut ta, 0.99) as f64, quantile(&mut tb, 0.99) as f64))
}

/// 90 % intervals of the two ratios, resampling each arm's windows with replacement
/// (a fixed xorshift seed: the same files give the same interval).
pub(super) fn bootstrap(a: &Windows, b: &Windows, iterations: usize) -> ([f64; 2], [f64; 2]) {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n.max(1) as u64) as usize
    };
    let (mut miss, mut p99) = (Vec::new(), Vec::new());
    for _ in 0..iterations {
        let ra: Vec<&(u64, u64, Vec<u32>)> = (0..a.len()).map(|_| &a[next(a.len())]).collect();
        let rb: Vec<&(u64, u64, Vec<u32>)> = (0..b.len()).map(|_| &b[next(b.len())]).collect();
        let ((ma, mut ta), (mb, mut tb)) = (pooled(&ra), pooled(&rb));
        if mb > 0.0 {
            miss.push(ma / mb);
        }
        let (qa, qb) = (quantile(&mut ta, 0.99), quantile(&mut tb, 0.99));
        if qb > 0 {
            p99.push(qa as f64 / qb as f64);
        }
    }
    let interval = |mut v: Vec<f64>| {
        if v.is_empty() {
            return [f64::NAN, f64::NAN];
        }
        v.sort_by(f64::total_cmp);
        [v[v.len() / 20], v[v.len() - 1 - v.len() / 20]]
    };
    (interval(miss), interval(p99))
}

/// An observer attached against detached, in one run: the run's windows alternate (off, on,
/// off, ...), and the ticks of the first [`super::VIZ_SETTLE_S`] after each switch are left out
/// of both. The off windows split into two halves (alternate ones) give the same ratios for two
/// sets of windows that differ in nothing: the noise floor of the measurement.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct WindowedEffect {
    /// Windows with it detached.
    pub windows_off: usize,
    /// Windows with it attached.
    pub windows_on: usize,
    /// Length of a window, s.
    pub window_s: f64,
    /// The ticks counted with it detached (from the tick log, which does not know late
    /// answers: `late` is 0 in both arms).
    pub off: StressRow,
    /// The ticks counted with it attached.
    pub on: StressRow,
    /// Miss rate attached / detached.
    pub miss_rate_ratio: f64,
    /// Its 90 % bootstrap interval (windows resampled).
    pub miss_rate_ratio_ci90: [f64; 2],
    /// Round-trip p99 attached / detached.
    pub p99_ratio: f64,
    /// Its 90 % bootstrap interval.
    pub p99_ratio_ci90: [f64; 2],
    /// Miss rate of one half of the off windows / the other half (detached in both).
    pub noise_floor_miss_rate_ratio: f64,
    /// Round-trip p99 of one half of the off windows / the other half.
    pub noise_floor_p99_ratio: f64,
}

/// The two arms compared, with the noise floor from two halves of the detached windows; the
/// arms' rows are named `<what> off` and `<what> on`.
pub(super) fn compare(rate_hz: f64, what: &str, window_s: f64, off: &Windows, on: &Windows) -> WindowedEffect {
    let (miss_rate_ratio, p99_ratio) = ratios(on, off);
    let (miss_ci, p99_ci) = bootstrap(on, off, 400);
    let halves =
        |parity: usize| off.iter().enumerate().filter(|(i, _)| i % 2 == parity).map(|(_, w)| w.clone()).collect();
    let (a, b): (Windows, Windows) = (halves(0), halves(1));
    let (noise_miss, noise_p99) = ratios(&a, &b);
    WindowedEffect {
        windows_off: off.len(),
        windows_on: on.len(),
        window_s,
        off: arm_row(rate_hz, &format!("{what} off"), off),
        on: arm_row(rate_hz, &format!("{what} on"), on),
        miss_rate_ratio,
        miss_rate_ratio_ci90: miss_ci,
        p99_ratio,
        p99_ratio_ci90: p99_ci,
        noise_floor_miss_rate_ratio: noise_miss,
        noise_floor_p99_ratio: noise_p99,
    }
}

/// A table row for one arm.
fn arm_row(rate_hz: f64, what: &str, windows: &Windows) -> StressRow {
    let (rate, mut trips) = pooled(&windows.iter().collect::<Vec<_>>());
    let cycles: u64 = windows.iter().map(|w| w.0).sum();
    let misses: u64 = windows.iter().map(|w| w.1).sum();
    let mean =
        if trips.is_empty() { 0.0 } else { trips.iter().map(|&t| f64::from(t)).sum::<f64>() / trips.len() as f64 };
    let mut q = |x: f64| quantile(&mut trips, x);
    let round_trip = Percentiles {
        count: 0,
        min: q(0.0),
        p50: q(0.5),
        p90: q(0.9),
        p99: q(0.99),
        p999: q(0.999),
        p9999: q(0.9999),
        max: q(1.0),
        mean,
    };
    StressRow {
        rate_hz,
        transport: what.into(),
        trials: 1,
        cycles,
        misses,
        stalled_ticks: 0, // the windows count the ticks that ran
        miss_rate: rate,
        late: 0,
        controller_compute_p50_ns: None,
        round_trip: Percentiles { count: trips.len() as u64, ..round_trip },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant::realtime::{TICK_MISS, TICK_NONE};

    #[test]
    fn ticks_go_to_their_windows_and_the_ratios_follow() {
        // 40 ticks of 10 ns from t = 1000: window 0 (off) ticks 0-19, window 1 (on) 20-39, each
        // counted from its 5th tick.
        let mut ticks = vec![100u32; 40];
        ticks[0] = TICK_NONE;
        ticks[3] = TICK_MISS; // before the counted part of window 0
        ticks[30] = TICK_MISS;
        ticks[31] = TICK_MISS;
        ticks[32] = 400;
        let spans = [(false, 1000 + 50, 1000 + 200), (true, 1000 + 250, 1000 + 400)];
        let (off, on) = split_ticks(&ticks, 1000, 10, &spans);
        assert_eq!((off.len(), on.len()), (1, 1));
        assert_eq!((off[0].0, off[0].1), (15, 0)); // ticks 5..20
        assert_eq!((on[0].0, on[0].1), (15, 2)); // ticks 25..40
        let (miss_ratio, p99_ratio) = ratios(&on, &off);
        assert!(miss_ratio.is_nan(), "{miss_ratio}"); // no misses detached: no ratio
        assert_eq!(p99_ratio, 4.0);
        let (_, p99_interval) = bootstrap(&on, &off, 50);
        assert_eq!(p99_interval, [4.0, 4.0]); // one window per arm: every resample is the same
    }

    #[test]
    fn quantiles_are_order_statistics() {
        let mut v: Vec<u32> = (1..=100).rev().collect();
        assert_eq!(quantile(&mut v, 0.5), 51);
        assert_eq!(quantile(&mut v, 0.99), 100);
        assert_eq!(quantile(&mut v, 0.0), 1);
        assert_eq!(quantile(&mut [], 0.99), 0);
    }
}
