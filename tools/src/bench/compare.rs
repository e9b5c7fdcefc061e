//! `armloop bench --compare A.json B.json`: two `bench.json` files side by side, from two
//! hosts or two versions: each one's host and load, then every ratio and every figure's p99
//! with B / A, so a change or a host is judged by the same numbers the bench prints.

use crate::error::ToolError;
use serde_json::Value;
use std::path::Path;

/// Reads both files and renders the comparison.
pub fn compare_files(a: &Path, b: &Path) -> Result<String, ToolError> {
    let read = |p: &Path| -> Result<Value, ToolError> {
        let text = std::fs::read_to_string(p).map_err(|e| ToolError::File {
            file: p.display().to_string(),
            reason: e.to_string(),
        })?;
        let v: Value = serde_json::from_str(&text).map_err(|e| ToolError::File {
            file: p.display().to_string(),
            reason: format!("not JSON: {e}"),
        })?;
        if v.get("ratios").and_then(Value::as_array).is_none()
            || v.get("medians").and_then(Value::as_array).is_none()
        {
            return Err(ToolError::File {
                file: p.display().to_string(),
                reason: "not a bench.json (no `ratios` and `medians`): `armloop bench` writes one"
                    .to_string(),
            });
        }
        Ok(v)
    };
    Ok(compare(
        &read(a)?,
        &read(b)?,
        &a.display().to_string(),
        &b.display().to_string(),
    ))
}

fn host_line(tag: &str, name: &str, v: &Value) -> String {
    let h = &v["host"];
    let loads: Vec<String> = v["each_run"]
        .as_array()
        .map(|runs| {
            runs.iter()
                .filter_map(|r| r["load"]["loadavg_start"][0].as_f64())
                .map(|l| format!("{l:.2}"))
                .collect()
        })
        .unwrap_or_default();
    format!(
        "  {tag}: {name}\n     {} × {}, kernel {} ({}); {} µs period, {} s per measurement, {} run(s); load average at each run's start: {}\n",
        h["cpu_model"].as_str().unwrap_or("?"),
        h["cpus"].as_u64().unwrap_or(0),
        h["kernel_release"].as_str().unwrap_or("?"),
        h["kernel_preempt"].as_str().unwrap_or("?"),
        v["period_us"].as_u64().unwrap_or(0),
        v["duration_s"].as_u64().unwrap_or(0),
        v["runs"].as_u64().unwrap_or(0),
        if loads.is_empty() {
            "not recorded".to_string()
        } else {
            loads.join(", ")
        }
    )
}

/// `(label, value)` of every entry of `v[list]`, `value` read from `field`.
fn entries(v: &Value, list: &str, field: &str) -> Vec<(String, f64)> {
    v[list]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|e| {
                    Some((
                        e["label"].as_str()?.to_string(),
                        e[field].as_f64().unwrap_or(f64::NAN),
                    ))
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Rows for every label of A, then those only B has; a label missing on one side shows "-".
fn side_by_side(a: &[(String, f64)], b: &[(String, f64)]) -> String {
    let mut labels: Vec<&String> = a.iter().map(|(l, _)| l).collect();
    for (l, _) in b {
        if !labels.contains(&l) {
            labels.push(l);
        }
    }
    let find = |side: &[(String, f64)], l: &str| side.iter().find(|(x, _)| x == l).map(|e| e.1);
    let fmt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    let mut out = String::new();
    for l in labels {
        let (x, y) = (find(a, l), find(b, l));
        let ratio = match (x, y) {
            (Some(x), Some(y)) if x != 0.0 && x.is_finite() && y.is_finite() => {
                format!("{:.2}", y / x)
            }
            _ => "-".to_string(),
        };
        out += &format!("  {l:<50} {:>10} {:>10} {ratio:>8}\n", fmt(x), fmt(y));
    }
    out
}

/// The comparison of two parsed `bench.json` files.
pub fn compare(a: &Value, b: &Value, a_name: &str, b_name: &str) -> String {
    let mut out = String::from("armloop bench --compare\n");
    out += &host_line("A", a_name, a);
    out += &host_line("B", b_name, b);
    out += &format!(
        "  {:<50} {:>10} {:>10} {:>8}\n",
        "ratio or target figure (median)", "A", "B", "B / A"
    );
    out += &side_by_side(
        &entries(a, "ratios", "median"),
        &entries(b, "ratios", "median"),
    );
    out += &format!(
        "  {:<50} {:>10} {:>10} {:>8}\n",
        "figure p99 (µs, median)", "A", "B", "B / A"
    );
    out += &side_by_side(&entries(a, "medians", "p99"), &entries(b, "medians", "p99"));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn bench(p99: f64, ratio: f64, extra: bool) -> Value {
        let mut medians = vec![json!({"label": "(a) bare loop wake-up", "p99": p99})];
        if extra {
            medians.push(json!({"label": "(c) timer spin: wake-up", "p99": 5.0}));
        }
        json!({
            "period_us": 1000, "duration_s": 10, "runs": 5,
            "host": {"cpu_model": "Test CPU", "cpus": 2, "kernel_release": "6.1", "kernel_preempt": "full"},
            "medians": medians,
            "ratios": [{"label": "timer wake-up p99 / bare-loop p99", "median": ratio}],
            "each_run": [{"load": {"loadavg_start": [0.5, 0.1, 0.0]}}],
        })
    }

    #[test]
    fn two_reports_side_by_side_with_their_ratio() {
        let text = compare(
            &bench(40.0, 1.1, false),
            &bench(20.0, 0.99, true),
            "a.json",
            "b.json",
        );
        assert!(
            text.contains("A: a.json") && text.contains("B: b.json"),
            "{text}"
        );
        assert!(
            text.contains("load average at each run's start: 0.50"),
            "{text}"
        );
        let line = |l: &str| text.lines().find(|x| x.contains(l)).unwrap().to_string();
        let bare = line("(a) bare loop wake-up");
        assert!(
            bare.contains("40.00") && bare.contains("20.00") && bare.trim_end().ends_with("0.50"),
            "{bare}"
        );
        let r = line("timer wake-up p99 / bare-loop p99");
        assert!(r.trim_end().ends_with("0.90"), "{r}");
        // Only B measured it: shown, with no ratio.
        let spin = line("(c) timer spin: wake-up");
        assert!(
            spin.contains(" - ") && spin.trim_end().ends_with('-'),
            "{spin}"
        );
    }

    #[test]
    fn a_file_that_is_not_a_bench_report_is_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("armloop-compare-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (good, bad) = (dir.join("good.json"), dir.join("summary.json"));
        std::fs::write(&good, bench(1.0, 1.0, false).to_string()).unwrap();
        std::fs::write(&bad, "{\"timing\": {}}").unwrap();
        let e = compare_files(&good, &bad).unwrap_err().to_string();
        assert!(
            e.contains("summary.json") && e.contains("not a bench.json"),
            "{e}"
        );
        let e = compare_files(&good, &dir.join("missing.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.json"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
