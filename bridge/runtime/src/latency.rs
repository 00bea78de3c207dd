//! Latency recording: preallocated HdrHistograms (recording neither allocates nor locks), their
//! percentiles for summaries, HdrHistogram's percentile-distribution text format (`.hgrm`) and
//! its interval log (`.hlog`, one compressed histogram per interval, for HdrHistogram's plotters
//! and `HistogramLogProcessor`).

use std::fmt::Write as _;
use std::path::Path;

use hdrhistogram::Histogram;

use bridge::summary::Percentiles;

use crate::files::{self, FileError};

/// Largest value a histogram tracks exactly, ns (60 s); larger ones are recorded as this.
const HIGHEST_NS: u64 = 60_000_000_000;

/// A histogram of durations in nanoseconds, 3 significant digits, 1 ns to 60 s.
#[derive(Debug, Clone)]
pub struct LatencyHistogram {
    histogram: Histogram<u64>,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyHistogram {
    /// An empty histogram with all its buckets allocated.
    pub fn new() -> Self {
        // Constant bounds that hdrhistogram accepts (low >= 1, high >= 2·low, sigfig <= 5): no
        // input of a user or a peer reaches this.
        #[allow(clippy::expect_used)]
        let histogram = Histogram::new_with_bounds(1, HIGHEST_NS, 3).expect("valid constant histogram bounds");
        Self { histogram }
    }

    /// Records one duration, ns (0 is recorded as 1 ns, beyond 60 s as 60 s). No allocation.
    #[inline]
    pub fn record(&mut self, ns: u64) {
        self.histogram.saturating_record(ns.clamp(1, HIGHEST_NS));
    }

    /// Number of values recorded.
    pub fn count(&self) -> u64 {
        self.histogram.len()
    }

    /// Forgets every value (keeps the buckets).
    pub fn reset(&mut self) {
        self.histogram.reset();
    }

    /// The value at quantile `q` (0 to 1), ns; 0 when empty.
    pub fn value_at_quantile(&self, q: f64) -> u64 {
        if self.histogram.is_empty() { 0 } else { self.histogram.value_at_quantile(q.clamp(0.0, 1.0)) }
    }

    /// The summary percentiles.
    pub fn percentiles(&self) -> Percentiles {
        let h = &self.histogram;
        if h.is_empty() {
            return Percentiles::default();
        }
        Percentiles {
            count: h.len(),
            min: h.min(),
            p50: h.value_at_quantile(0.5),
            p90: h.value_at_quantile(0.9),
            p99: h.value_at_quantile(0.99),
            p999: h.value_at_quantile(0.999),
            p9999: h.value_at_quantile(0.9999),
            max: h.max(),
            mean: h.mean(),
        }
    }

    /// The percentile distribution in HdrHistogram's standard text format (as Java's
    /// `outputPercentileDistribution` prints it), values in microseconds.
    pub fn to_hgrm(&self) -> String {
        let h = &self.histogram;
        let scale = 1000.0;
        let mut out = String::new();
        let _ = writeln!(out, "{:>12} {:>14} {:>10} {:>14}\n", "Value", "Percentile", "TotalCount", "1/(1-Percentile)");
        let mut total = 0u64;
        if !h.is_empty() {
            for v in h.iter_quantiles(5) {
                total += v.count_since_last_iteration();
                let q = v.quantile_iterated_to();
                let value = v.value_iterated_to() as f64 / scale;
                if q < 1.0 {
                    let _ = writeln!(out, "{value:12.3} {q:2.12} {total:10} {:14.2}", 1.0 / (1.0 - q));
                } else {
                    let _ = writeln!(out, "{value:12.3} {q:2.12} {total:10}");
                }
            }
        }
        let _ = writeln!(out, "#[Mean    = {:12.3}, StdDeviation   = {:12.3}]", h.mean() / scale, h.stdev() / scale);
        let _ = writeln!(out, "#[Max     = {:12.3}, Total count    = {:12}]", h.max() as f64 / scale, h.len());
        let _ = writeln!(out, "#[Buckets = {:12}, SubBuckets     = {:12}]", h.buckets(), h.distinct_values());
        out
    }

    /// Writes [`Self::to_hgrm`] to a file, whole.
    pub fn write_hgrm(&self, path: &Path) -> Result<(), FileError> {
        files::write_atomic(path, self.to_hgrm().as_bytes())
    }
}

/// Reads the percentile distribution of an `.hgrm` file (the format of
/// [`LatencyHistogram::to_hgrm`], and of HdrHistogram's tools): its (value, cumulative fraction)
/// rows in order, values in the file's unit (µs). A line that is not a row, a header or a
/// comment is an error naming it.
pub fn parse_hgrm(text: &str) -> Result<Vec<(f64, f64)>, String> {
    let mut rows: Vec<(f64, f64)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with("Value") {
            continue;
        }
        let mut fields = line.split_whitespace().map(str::parse::<f64>);
        let (Some(Ok(value)), Some(Ok(q))) = (fields.next(), fields.next()) else {
            return Err(format!("line {}: not a value and a percentile: `{line}`", i + 1));
        };
        let in_order = rows.last().is_none_or(|&(v, p)| value >= v && q >= p);
        if !(value.is_finite() && value >= 0.0 && (0.0..=1.0).contains(&q) && in_order) {
            return Err(format!("line {}: values and percentiles must be finite, non-negative and rising", i + 1));
        }
        rows.push((value, q));
    }
    if rows.is_empty() {
        return Err("no percentile rows".to_string());
    }
    Ok(rows)
}

/// Writes an interval log (`.hlog`): each `(start, duration, histogram)` as one line, start
/// relative to the log's start; values in ns (the max column in ms).
pub fn write_hlog(
    path: &Path,
    comment: &str,
    intervals: &[(std::time::Duration, std::time::Duration, LatencyHistogram)],
) -> Result<(), FileError> {
    use hdrhistogram::serialization::V2DeflateSerializer;
    use hdrhistogram::serialization::interval_log::{IntervalLogWriterBuilder, IntervalLogWriterError};
    let error = |source| FileError::io("writing", path, source);
    let mut out = Vec::new();
    let mut serializer = V2DeflateSerializer::new();
    let mut log = IntervalLogWriterBuilder::new()
        .add_comment(comment)
        .with_max_value_divisor(1e6)
        .begin_log_with(&mut out, &mut serializer)
        .map_err(error)?;
    for (start, duration, h) in intervals {
        log.write_histogram(&h.histogram, *start, *duration, None).map_err(|e| match e {
            IntervalLogWriterError::IoError(e) => error(e),
            IntervalLogWriterError::SerializeError(e) => FileError::parse(path, format!("{e:?}")),
        })?;
    }
    files::write_atomic(path, &out)
}

/// Writes each named histogram as `<dir>/<name>` in the `.hgrm` format.
pub fn write_hgrm_files(dir: &Path, histograms: &[(&str, &LatencyHistogram)]) -> Result<(), FileError> {
    histograms.iter().try_for_each(|(name, h)| h.write_hgrm(&dir.join(name)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_interval_log_reads_back() {
        use hdrhistogram::serialization::Deserializer;
        use hdrhistogram::serialization::interval_log::{IntervalLogIterator, LogEntry};
        let mut intervals = Vec::new();
        for i in 0..3u64 {
            let mut h = LatencyHistogram::new();
            for v in 1..=100 {
                h.record(v * 1000 * (i + 1));
            }
            intervals.push((std::time::Duration::from_secs(i), std::time::Duration::from_secs(1), h));
        }
        let path = std::env::temp_dir().join(format!("hlog-test-{}.hlog", std::process::id()));
        write_hlog(&path, "round trip, ns", &intervals).unwrap();
        let text = std::fs::read(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        let mut maxima = Vec::new();
        for entry in IntervalLogIterator::new(&text) {
            if let Ok(LogEntry::Interval(h)) = entry {
                use base64::Engine as _;
                let bytes = base64::engine::general_purpose::STANDARD.decode(h.encoded_histogram()).unwrap();
                let back: hdrhistogram::Histogram<u64> =
                    Deserializer::new().deserialize(&mut std::io::Cursor::new(bytes)).unwrap();
                assert_eq!(back.len(), 100);
                maxima.push(back.max());
            }
        }
        assert_eq!(maxima.len(), 3);
        assert!(maxima.windows(2).all(|w| w[0] < w[1]), "{maxima:?}");
        assert!(String::from_utf8_lossy(&text).contains("round trip, ns"));
    }

    #[test]
    fn percentiles_and_hgrm() {
        let mut h = LatencyHistogram::new();
        for v in 1..=10_000u64 {
            h.record(v * 100);
        }
        h.record(0);
        h.record(u64::MAX);
        let p = h.percentiles();
        assert_eq!(p.count, 10_002);
        assert_eq!(p.min, 1);
        assert!((499_000..=501_000).contains(&p.p50), "{p:?}");
        assert!(p.max >= 59_000_000_000);
        let text = h.to_hgrm();
        assert!(text.starts_with("       Value     Percentile TotalCount 1/(1-Percentile)\n\n"), "{text}");
        assert!(text.contains("#[Max     ="));
        let last = text.lines().rev().find(|l| !l.starts_with('#') && !l.is_empty()).unwrap();
        assert!(last.contains("1.000000000000"), "{last}");
        assert!(last.trim_end().ends_with("10002"), "{last}");
    }

    #[test]
    fn an_hgrm_file_reads_back_as_its_distribution() {
        let mut h = LatencyHistogram::new();
        for v in 1..=1000u64 {
            h.record(v * 1000); // 1 µs to 1 ms
        }
        let rows = super::parse_hgrm(&h.to_hgrm()).unwrap();
        let &(last, q) = rows.last().unwrap();
        assert_eq!(q, 1.0);
        assert!((last - 1000.0).abs() < 1.0, "{last}");
        let median = rows.iter().find(|r| r.1 >= 0.5).unwrap().0;
        assert!((median - 500.0).abs() < 5.0, "{median}");
        assert!(super::parse_hgrm("  12.0 zero 3\n").unwrap_err().contains("line 1"));
        assert!(super::parse_hgrm("# nothing\n").is_err());
    }
}
