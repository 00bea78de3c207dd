"""A preallocated latency histogram (HdrHistogram's bucketing, 3 significant digits, 1 ns to
60 s): recording allocates nothing, and the percentiles come out as the Rust summaries have them."""

_SUB = 2048  # sub-buckets per power of two (3 significant digits)
_HALF = _SUB // 2
_SHIFT = _SUB.bit_length() - 1  # 11
HIGHEST_NS = 60_000_000_000


def _index(v):
    e = v.bit_length() - _SHIFT
    return v if e <= 0 else _HALF * e + (v >> e)


def _highest_equivalent(i):
    e = max(0, i // _HALF - 1)
    return ((i - _HALF * e) << e) + (1 << e) - 1


class Histogram:
    """Durations in ns; 0 is recorded as 1 ns, beyond 60 s as 60 s."""

    def __init__(self):
        self.counts = [0] * (_index(HIGHEST_NS) + 1)
        self.count = 0
        self.total = 0
        self.min = HIGHEST_NS
        self.max = 0

    def record(self, ns):
        """Records one duration, ns."""
        ns = 1 if ns < 1 else min(ns, HIGHEST_NS)
        e = ns.bit_length() - _SHIFT
        self.counts[ns if e <= 0 else _HALF * e + (ns >> e)] += 1
        self.count += 1
        self.total += ns
        self.min = min(self.min, ns)
        self.max = max(self.max, ns)

    def value_at_quantile(self, q):
        """The smallest recorded value (its bucket's highest equivalent) with a fraction q at or below it."""
        wanted = max(1, int(q * self.count + 0.5))
        seen = 0
        for i, c in enumerate(self.counts):
            seen += c
            if c and seen >= wanted:
                return min(_highest_equivalent(i), self.max)
        return self.max

    def percentiles(self):
        """count, min, p50, p90, p99, p999, p9999, max (ints, ns) and mean (float), as in the Rust summaries."""
        if self.count == 0:
            keys = ("count", "min", "p50", "p90", "p99", "p999", "p9999", "max")
            return dict({k: 0 for k in keys}, mean=0.0)
        q = self.value_at_quantile
        return {
            "count": self.count,
            "min": self.min,
            "p50": q(0.5),
            "p90": q(0.9),
            "p99": q(0.99),
            "p999": q(0.999),
            "p9999": q(0.9999),
            "max": self.max,
            "mean": self.total / self.count,
        }
