//! `armloop report DIR`: the timing table of a run folder (every figure's p50 … max from its
//! `.hlog` interval log, deadline misses, skipped releases, trigger mode, what the machine was)
//! and two PNG plots: the percentile distribution on HdrHistogram's 1/(1−p) axis, and latency
//! over time from `telemetry.csv`.

use crate::error::ToolError;
use crate::plot::{self, Chart, Series, Style};
use crate::summary::{self, Summary};
use armloop_rt::Percentiles;
use armloop_rt::{read_hlog, HlogData};
use controller::ControllerReport;
use plant_emulator::report::PlantReport;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Every timing figure a run folder may hold: (file stem, label in tables and plots).
pub const FIGURES: [(&str, &str); 5] = [
    ("wakeup_latency", "wake-up latency"),
    ("execution", "execution time"),
    ("sensor_to_command", "sensor→command"),
    ("round_trip", "round trip"),
    ("plant_tick_latency", "plant tick latency"),
];

/// The percentile-distribution plot's file name.
pub const PERCENTILE_PNG: &str = "latency_percentiles.png";
/// The latency-over-time plot's file name.
pub const OVER_TIME_PNG: &str = "latency_over_time.png";

/// One row of the table (µs).
#[derive(Debug, Clone, PartialEq)]
pub struct FigureRow {
    pub figure: String,
    pub label: String,
    /// "hlog" (merged interval log) or "json" (the daemon's report).
    pub source: &'static str,
    pub q: Percentiles,
}

/// What `report` found in a run folder.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub dir: PathBuf,
    pub summary: Option<Summary>,
    pub machine: Vec<String>,
    pub rows: Vec<FigureRow>,
    pub plots: Vec<PathBuf>,
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Option<T> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1_000.0
}

fn json_quantiles(s: &Summary, figure: &str) -> Option<Percentiles> {
    let t = &s.timing;
    match figure {
        "wakeup_latency" => Some(t.wakeup_latency_us),
        "execution" => Some(t.execution_us),
        "sensor_to_command" => Some(t.sensor_to_command_us),
        "round_trip" => Some(t.round_trip_us),
        "plant_tick_latency" => t.plant_tick_latency_us,
        _ => None,
    }
    .filter(|q| q.count > 0)
}

/// The summary of a run folder: `summary.json`, else merged from the daemons' reports.
pub fn load_summary(dir: &Path) -> Option<Summary> {
    if let Some(s) = read_json::<Summary>(&dir.join("summary.json")) {
        return Some(s);
    }
    let c: ControllerReport = read_json(&dir.join("controller-report.json"))?;
    let p: Option<PlantReport> = read_json(&dir.join("plant-report.json"));
    Some(summary::build(&c, p.as_ref(), "hil", BTreeMap::new()))
}

fn machine_notes(dir: &Path, s: Option<&Summary>) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(c) = read_json::<ControllerReport>(&dir.join("controller-report.json")) {
        let h = &c.rt.host;
        out.push(format!(
            "host: {} × {} CPUs, kernel {} ({})",
            h.cpu_model, h.cpus, h.kernel_release, h.kernel_preempt
        ));
    }
    let describe = |who: &str, r: &armloop_rt::RtReport| {
        format!(
            "{who}: {} priority {}, CPU {}, memory {}, cpu_dma_latency {}",
            r.policy,
            r.priority,
            r.cpu
                .map(|c| c.to_string())
                .unwrap_or_else(|| "not pinned".to_string()),
            if r.memory_locked {
                "locked"
            } else {
                "NOT locked"
            },
            if r.cpu_dma_latency_held {
                "held at 0"
            } else {
                "not held"
            }
        )
    };
    if let Some(c) = read_json::<ControllerReport>(&dir.join("controller-report.json")) {
        out.push(describe("controller", &c.rt.obtained));
        for d in &c.rt.obtained.degraded {
            out.push(format!("controller DEGRADED: {d}"));
        }
    } else if let Some(s) = s {
        out.push(format!(
            "controller: {} priority {}, kernel {}",
            s.rt.policy, s.rt.priority, s.rt.kernel_preempt
        ));
    }
    if let Some(p) = read_json::<PlantReport>(&dir.join("plant-report.json")) {
        out.push(describe("plant", &p.driver.rt));
        for d in &p.driver.rt.degraded {
            out.push(format!("plant DEGRADED: {d}"));
        }
    }
    out
}

/// Each figure's label and decoded interval log.
pub type FigureLogs = Vec<(String, HlogData)>;

/// Reads every figure of `dir` (interval logs first, the JSON reports as fallback).
pub fn figure_rows(
    dir: &Path,
    s: Option<&Summary>,
) -> Result<(Vec<FigureRow>, FigureLogs), ToolError> {
    let mut rows = Vec::new();
    let mut logs = Vec::new();
    for (figure, label) in FIGURES {
        let path = dir.join(armloop_rt::hlog_file_name(figure));
        if path.is_file() {
            let data = read_hlog(&path).map_err(|e| ToolError::File {
                file: path.display().to_string(),
                reason: e.to_string(),
            })?;
            rows.push(FigureRow {
                figure: figure.to_string(),
                label: label.to_string(),
                source: "hlog",
                q: Percentiles::of_ns(&data.total),
            });
            logs.push((label.to_string(), data));
        } else if let Some(q) = s.and_then(|s| json_quantiles(s, figure)) {
            rows.push(FigureRow {
                figure: figure.to_string(),
                label: label.to_string(),
                source: "json",
                q,
            });
        }
    }
    Ok((rows, logs))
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

/// Builds the report of `dir`: reads everything and writes the two PNGs into `dir`.
pub fn build(dir: &Path) -> Result<RunReport, ToolError> {
    if !dir.is_dir() {
        return Err(ToolError::File {
            file: dir.display().to_string(),
            reason: "not a run folder (no such directory); give the folder `armloop run` printed"
                .to_string(),
        });
    }
    let summary = load_summary(dir);
    let (rows, logs) = figure_rows(dir, summary.as_ref())?;
    if rows.is_empty() {
        return Err(ToolError::File {
            file: dir.display().to_string(),
            reason: "holds no timing figures (no .hlog files, no summary.json or controller-report.json)".to_string(),
        });
    }
    let mut plots = Vec::new();
    if !logs.is_empty() {
        let path = dir.join(PERCENTILE_PNG);
        let series: Vec<Series> = logs
            .iter()
            .map(|(l, d)| percentile_series(l, &d.total))
            .collect();
        let title = match summary.as_ref() {
            Some(s) => format!(
                "{}: latency by percentile ({} µs period, {} trigger)",
                s.scenario,
                s.period_us,
                trigger_of(s)
            ),
            None => "latency by percentile".to_string(),
        };
        let mut chart = Chart::new(&title, "percentile", "latency (µs)");
        chart.x_log = true;
        chart.y_log = true;
        chart.x_format = Some(&plot::percentile_label);
        plot::draw(&path, &chart, &series)?;
        plots.push(path);
    }
    let csv_path = dir.join("telemetry.csv");
    if csv_path.is_file() {
        let series = over_time_series(&csv_path)?;
        if series.iter().any(|s| !s.points.is_empty()) {
            let path = dir.join(OVER_TIME_PNG);
            let mut chart = Chart::new(
                "latency over time (every cycle)",
                "time (s)",
                "latency (µs)",
            );
            chart.y_log = true;
            chart.style = Style::Dots;
            plot::draw(&path, &chart, &series)?;
            plots.push(path);
        }
    }
    Ok(RunReport {
        dir: dir.to_path_buf(),
        machine: machine_notes(dir, summary.as_ref()),
        summary,
        rows,
        plots,
    })
}

fn trigger_of(s: &Summary) -> &str {
    if s.timing.trigger.is_empty() {
        "timer"
    } else {
        &s.timing.trigger
    }
}

/// The printed table.
pub fn render(r: &RunReport) -> String {
    let mut out = String::new();
    match &r.summary {
        Some(s) => {
            out += &format!(
                "armloop report {}: {} ({}), {} trigger, {} µs period, {} cycles, {:.2} s, ended {}\n",
                r.dir.display(),
                s.scenario,
                s.law,
                trigger_of(s),
                s.period_us,
                s.cycles,
                s.duration_s,
                s.end_reason
            );
        }
        None => {
            out += &format!(
                "armloop report {} (no summary: figures from the interval logs only)\n",
                r.dir.display()
            )
        }
    }
    out += &format!(
        "  {:<20} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}  (µs)\n",
        "figure", "count", "p50", "p90", "p99", "p99.9", "p99.99", "max"
    );
    for row in &r.rows {
        let q = &row.q;
        out += &format!(
            "  {:<20} {:>9} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1}{}\n",
            row.label,
            q.count,
            q.p50,
            q.p90,
            q.p99,
            q.p999,
            q.p9999,
            q.max,
            if row.source == "json" {
                "  (from the JSON report)"
            } else {
                ""
            }
        );
    }
    if let Some(s) = &r.summary {
        let t = &s.timing;
        let rate = if s.cycles > 0 {
            100.0 * t.deadline_misses as f64 / s.cycles as f64
        } else {
            0.0
        };
        out += &format!(
            "  deadline misses      {} of {} cycles ({rate:.3} %), budget {} µs after the release\n",
            t.deadline_misses, s.cycles, t.deadline_budget_us
        );
        out += &format!(
            "  skipped releases     controller {}, plant {}\n",
            t.skipped_releases,
            t.plant_skipped_releases
                .map(|v| v.to_string())
                .unwrap_or_else(|| "-".to_string())
        );
        out += &format!(
            "  allocations          {} from the heap in the loop\n",
            s.rt.allocations_in_loop
        );
    }
    for m in &r.machine {
        out += &format!("  {m}\n");
    }
    for p in &r.plots {
        out += &format!("  plot                 {}\n", p.display());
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

    #[test]
    fn a_missing_folder_is_a_clear_error() {
        let e = build(Path::new("/no/such/run")).unwrap_err().to_string();
        assert!(
            e.contains("/no/such/run") && e.contains("run folder"),
            "{e}"
        );
    }
}
