//! The plotted series of `armloop report`: the percentile distribution of a histogram on
//! HdrHistogram's 1/(1−p) axis, and per-cycle latencies over time from `telemetry.csv`,
//! decimated so that every spike stays visible.

use crate::error::ToolError;
use crate::plot::{self, Series};
use std::path::Path;

fn us(ns: u64) -> f64 {
    ns as f64 / 1_000.0
}

/// The percentile-distribution series of a histogram (x = 1/(1−p), y = µs).
pub fn percentile_series(name: &str, h: &hdrhistogram::Histogram<u64>) -> Series {
    let mut points = Vec::new();
    if !h.is_empty() {
        for v in h.iter_quantiles(5) {
            let q = v.quantile_iterated_to();
            if q >= 1.0 {
                break;
            }
            points.push((plot::percentile_x(q), us(v.value_iterated_to())));
        }
        // The maximum at the percentile of the last value.
        let last_q = 1.0 - 1.0 / h.len() as f64;
        points.push((plot::percentile_x(last_q.max(0.0)), us(h.max())));
    }
    Series {
        name: name.to_string(),
        points,
    }
}

/// Columns of telemetry.csv plotted over time: (column, label).
const OVER_TIME_COLUMNS: [(&str, &str); 4] = [
    ("wakeup_latency_us", "wake-up latency"),
    ("execution_us", "execution time"),
    ("sensor_to_command_us", "sensor→command"),
    ("round_trip_us", "round trip"),
];

/// At most this many points per series in the over-time plot; beyond it each bin keeps its
/// smallest and largest value, so every spike stays visible.
const MAX_POINTS: usize = 60_000;

/// Per-cycle latencies over time from `telemetry.csv`.
pub fn over_time_series(csv_path: &Path) -> Result<Vec<Series>, ToolError> {
    let err = |reason: String| ToolError::File {
        file: csv_path.display().to_string(),
        reason,
    };
    let mut rdr = csv::Reader::from_path(csv_path).map_err(|e| err(e.to_string()))?;
    let headers = rdr.headers().map_err(|e| err(e.to_string()))?.clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let t_col = col("t_s").ok_or_else(|| err("no column `t_s`".to_string()))?;
    let cols: Vec<(usize, &str)> = OVER_TIME_COLUMNS
        .iter()
        .filter_map(|(c, label)| col(c).map(|i| (i, *label)))
        .collect();
    let mut raw: Vec<Vec<(f64, f64)>> = vec![Vec::new(); cols.len()];
    for rec in rdr.records() {
        let rec = rec.map_err(|e| err(e.to_string()))?;
        let Some(t) = rec.get(t_col).and_then(|v| v.parse::<f64>().ok()) else {
            continue;
        };
        for (k, (i, _)) in cols.iter().enumerate() {
            if let Some(v) = rec.get(*i).and_then(|v| v.parse::<f64>().ok()) {
                if v > 0.0 {
                    raw[k].push((t, v));
                }
            }
        }
    }
    Ok(cols
        .iter()
        .zip(raw)
        .map(|((_, label), pts)| Series {
            name: label.to_string(),
            points: decimate(pts, MAX_POINTS),
        })
        .collect())
}

/// Keeps at most `max` points: per bin, the smallest and the largest value.
pub fn decimate(pts: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    if pts.len() <= max || max < 2 {
        return pts;
    }
    let bin = pts.len().div_ceil(max / 2);
    let mut out = Vec::with_capacity(max);
    for chunk in pts.chunks(bin) {
        let lo = chunk
            .iter()
            .copied()
            .fold((0.0, f64::INFINITY), |a, p| if p.1 < a.1 { p } else { a });
        let hi =
            chunk.iter().copied().fold(
                (0.0, f64::NEG_INFINITY),
                |a, p| if p.1 > a.1 { p } else { a },
            );
        out.push(lo);
        out.push(hi);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_spikes() {
        let mut pts: Vec<(f64, f64)> = (0..10_000).map(|i| (i as f64, 20.0)).collect();
        pts[5_555].1 = 5_000.0;
        let d = decimate(pts, 100);
        assert!(d.len() <= 100);
        assert!(d.iter().any(|p| p.1 == 5_000.0));
    }
}
