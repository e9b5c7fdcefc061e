//! Preallocated HdrHistograms for timing figures: recording never allocates, locks or fails.

use crate::error::RtError;
use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// Highest value a timing histogram holds (ns); larger values saturate (and `max` says so).
pub const MAX_TRACKABLE_NS: u64 = 60 * crate::NS_PER_S;

/// One timing figure (wake-up latency, execution time, round trip, ...) in nanoseconds.
#[derive(Debug, Clone)]
pub struct LatencyHistogram {
    hist: Histogram<u64>,
}

/// Percentiles of a timing figure, in microseconds, as every report shows them (the daemons'
/// reports, `summary.json`, `bench.json`, `armloop report`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Percentiles {
    pub count: u64,
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub p999: f64,
    pub p9999: f64,
    pub max: f64,
    /// Absent from `summary.json` files written before it was carried there: read as 0.
    #[serde(default)]
    pub mean: f64,
}

impl Percentiles {
    /// The percentiles (µs) of a histogram of nanosecond values (all zero when it is empty).
    pub fn of_ns(hist: &Histogram<u64>) -> Self {
        let us = |ns: u64| ns as f64 / 1_000.0;
        if hist.is_empty() {
            return Self::default();
        }
        Self {
            count: hist.len(),
            p50: us(hist.value_at_quantile(0.50)),
            p90: us(hist.value_at_quantile(0.90)),
            p99: us(hist.value_at_quantile(0.99)),
            p999: us(hist.value_at_quantile(0.999)),
            p9999: us(hist.value_at_quantile(0.9999)),
            max: us(hist.max()),
            mean: hist.mean() / 1_000.0,
        }
    }
}

impl LatencyHistogram {
    /// 1 ns .. 60 s with 3 significant digits, allocated once here.
    pub fn new() -> Result<Self, RtError> {
        let hist = Histogram::new_with_bounds(1, MAX_TRACKABLE_NS, 3)
            .map_err(|e| RtError::Histogram(format!("{e:?}")))?;
        Ok(Self { hist })
    }

    /// Records one value (ns); values beyond the range saturate. Allocation-free.
    pub fn record_ns(&mut self, value_ns: u64) {
        self.hist.saturating_record(value_ns.max(1));
    }

    /// Number of values recorded.
    pub fn count(&self) -> u64 {
        self.hist.len()
    }

    /// The underlying histogram (for interval logs and merging).
    pub fn inner(&self) -> &Histogram<u64> {
        &self.hist
    }

    /// Percentiles in µs (all zero when empty).
    pub fn percentiles_us(&self) -> Percentiles {
        Percentiles::of_ns(&self.hist)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_follow_the_recorded_values() {
        let mut h = LatencyHistogram::new().unwrap();
        for v in 1..=1000u64 {
            h.record_ns(v * 1_000);
        }
        let p = h.percentiles_us();
        assert_eq!(p.count, 1000);
        assert!((p.p50 - 500.0).abs() < 1.0, "{p:?}");
        assert!((p.p99 - 990.0).abs() < 1.0, "{p:?}");
        assert!((p.max - 1000.0).abs() < 1.0, "{p:?}");
    }

    #[test]
    fn huge_values_saturate_instead_of_failing() {
        let mut h = LatencyHistogram::new().unwrap();
        h.record_ns(u64::MAX);
        assert_eq!(h.count(), 1);
    }
}
