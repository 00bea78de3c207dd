//! cyclictest (rt-tests) beside the bench's probe, where it is installed: one thread at the
//! probe's interval, priority and CPU, its histogram read back as the probe's figures.

use std::process::Command;

use super::probe::Probe;

/// The histogram's last bucket, µs (later wakes are counted as overflows).
const HISTOGRAM_US: u64 = 100_000;

/// Runs cyclictest for `periods` periods of `period_ns` (SCHED_FIFO at `rt_priority`, else
/// SCHED_OTHER; pinned to `cpu`). `Ok(None)` where it is not installed.
pub fn run(
    period_ns: u64,
    periods: u64,
    cpu: Option<usize>,
    rt_priority: Option<i32>,
) -> Result<Option<Probe>, String> {
    let mut c = Command::new("cyclictest");
    c.args(["-q", "-m", "-t1"]).arg(format!("-i{}", (period_ns / 1000).max(1))).arg(format!("-l{periods}"));
    match rt_priority {
        Some(p) => c.arg(format!("-p{p}")),
        None => c.arg("--policy=other"),
    };
    if let Some(cpu) = cpu {
        c.arg(format!("-a{cpu}"));
    }
    c.arg(format!("-h{HISTOGRAM_US}"));
    let out = match c.output() {
        Ok(out) => out,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cyclictest: {e}")),
    };
    if !out.status.success() {
        return Err(format!("cyclictest failed ({}): {}", out.status, String::from_utf8_lossy(&out.stderr).trim()));
    }
    parse(&String::from_utf8_lossy(&out.stdout), period_ns).map(Some)
}

/// The figures of cyclictest's `-q -h` output: its histogram (`bucket_us count` lines), its
/// overflows and its maximum.
pub fn parse(text: &str, period_ns: u64) -> Result<Probe, String> {
    let mut buckets: Vec<(u64, u64)> = Vec::new();
    let (mut overflows, mut max_us) = (0u64, None);
    for line in text.lines() {
        let field = |key: &str| line.strip_prefix(key).and_then(|v| v.trim().parse::<u64>().ok());
        if let Some(v) = field("# Histogram Overflows:") {
            overflows = v;
        } else if let Some(v) = field("# Max Latencies:") {
            max_us = Some(v);
        } else if let Some((b, n)) = line.split_once(' ')
            && let (Ok(b), Ok(n)) = (b.parse::<u64>(), n.trim().parse::<u64>())
        {
            buckets.push((b, n));
        }
    }
    let max_us = max_us.ok_or("cyclictest printed no `# Max Latencies`")?;
    let total = buckets.iter().map(|b| b.1).sum::<u64>() + overflows;
    if total == 0 {
        return Err("cyclictest's histogram is empty".into());
    }
    let quantile = |q: f64| {
        // The bucket where the cumulative count reaches the rank; past the last, the maximum.
        let rank = (total as f64 * q).ceil().max(1.0) as u64;
        let mut cumulative = buckets.iter().scan(0u64, |seen, b| {
            *seen += b.1;
            Some((*seen, b.0))
        });
        cumulative.find(|(seen, _)| *seen >= rank).map_or(max_us, |(_, bucket)| bucket) as f64
    };
    let period_us = period_ns as f64 * 1e-3;
    let late = buckets.iter().filter(|b| b.0 as f64 > period_us).map(|b| b.1).sum::<u64>() + overflows;
    Ok(Probe {
        p50_us: quantile(0.5),
        p99_us: quantile(0.99),
        p999_us: quantile(0.999),
        max_us: max_us as f64,
        p999_band_us: {
            let (lo, hi) = super::probe::p999_band_quantiles(total);
            (quantile(lo), quantile(hi))
        },
        miss_share: late as f64 / total as f64,
        periods: total,
        wait: "cyclictest (clock_nanosleep)".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn its_histogram_gives_the_quantiles_and_the_late_share() {
        let text = "# /dev/cpu_dma_latency set to 0us\n000010 000900\n000011 000090\n000012 000000\n\
                    002000 000009\n# Total: 000000999\n# Min Latencies: 00010\n# Max Latencies: 05000\n\
                    # Histogram Overflows: 00001\n";
        let p = parse(text, 1_000_000).unwrap();
        assert_eq!((p.p50_us, p.p99_us, p.p999_us, p.max_us), (10.0, 11.0, 2000.0, 5000.0));
        assert_eq!((p.periods, p.miss_share), (1000, 10.0 / 1000.0));
        assert!(parse("000010 000000\n", 1_000_000).is_err());
    }
}
