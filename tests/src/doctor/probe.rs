//! The machine's timing as the loop would see it: the bench's own pacing ([`bridge::pacing`]) in
//! a wait mode, pinned and prioritised as `hil run` would be, waking at every period of a rate
//! for a while, each wake's lateness recorded.

use bridge::clock;
use bridge::pacing::{DEFAULT_SPIN_MARGIN_NS, Pacer, WaitMode};
use bridge_runtime::latency::LatencyHistogram;
use bridge_runtime::rt::RtOptions;
use serde::{Deserialize, Serialize};

/// Wake-up latency over a probe, µs, and the share of periods it would have missed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Probe {
    /// Median lateness of a wake past its period's start, µs.
    pub p50_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
    /// 99.9th percentile, µs.
    pub p999_us: f64,
    /// The latest wake, µs.
    pub max_us: f64,
    /// Wakes later than a whole period (the tick's answer would be late) / periods.
    pub miss_share: f64,
    /// The p99.9's band, µs: the values at the ranks two standard deviations either side of the
    /// p99.9's among the periods probed (a binomial count of the wakes beyond it). A threshold
    /// inside the band is one a second probe of the same length may fall either side of.
    #[serde(default)]
    pub p999_band_us: (f64, f64),
    /// Periods probed.
    pub periods: u64,
    /// The wait mode probed.
    pub wait: String,
}

/// Wakes at each of `periods` periods of `period_ns` in `wait`, on a thread set up with `rt`
/// (its notes returned), and records how late each wake was.
pub fn probe(period_ns: u64, periods: u64, wait: WaitMode, rt: &RtOptions) -> (Probe, Vec<String>) {
    let rt = rt.clone();
    let run = move || {
        let notes = bridge_runtime::rt::apply(&rt);
        let pacer = Pacer { mode: wait, margin_ns: DEFAULT_SPIN_MARGIN_NS };
        let mut h = LatencyHistogram::new();
        let mut missed = 0u64;
        let t0 = clock::now_ns() + 10 * period_ns;
        for k in 0..periods {
            let t_k = t0 + k * period_ns;
            let mut now = clock::now_ns();
            while now < t_k {
                pacer.idle_towards(t_k, now);
                now = clock::now_ns();
            }
            let late = now - t_k;
            h.record(late);
            missed += u64::from(late > period_ns);
        }
        (h, missed, notes)
    };
    let (h, missed, notes) = std::thread::spawn(run).join().unwrap_or_else(|_| (LatencyHistogram::new(), 0, vec![]));
    let p = h.percentiles();
    let us = |ns: u64| ns as f64 * 1e-3;
    let probe = Probe {
        p50_us: us(p.p50),
        p99_us: us(p.p99),
        p999_us: us(p.p999),
        max_us: us(p.max),
        p999_band_us: {
            let (lo, hi) = p999_band_quantiles(periods);
            (us(h.value_at_quantile(lo)), us(h.value_at_quantile(hi)))
        },
        miss_share: missed as f64 / periods.max(1) as f64,
        periods,
        wait: wait.to_string(),
    };
    (probe, notes)
}

/// The quantiles of the p99.9's band among `n` samples: the count of samples beyond the p99.9
/// is binomial, k = n/1000 with a standard deviation of about √k, so the ranks k ± 2√k from the
/// top bound it.
pub fn p999_band_quantiles(n: u64) -> (f64, f64) {
    let n = n.max(1) as f64;
    let k = n * 1e-3;
    let spread = 2.0 * k.sqrt();
    (1.0 - (k + spread) / n, 1.0 - (k - spread).max(0.0) / n)
}
