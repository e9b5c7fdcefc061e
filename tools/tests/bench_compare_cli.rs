//! `armloop bench --compare A.json B.json` as a user runs it: two bench reports (written here
//! in `bench.json`'s shape) side by side with exit 0; a file that is not a bench report, or a
//! missing one, refused with exit 2 and one line naming it; `--compare` with one file refused
//! by the argument parser.

use std::path::Path;
use std::process::{Command, Output};

fn armloop(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armloop"))
        .args(args)
        .output()
        .expect("start armloop")
}

fn bench_json(dir: &Path, name: &str, bare_p99: f64, ratio: f64) -> String {
    let v = serde_json::json!({
        "period_us": 1000, "duration_s": 10, "runs": 5,
        "host": {"cpu_model": "Test CPU", "cpus": 2, "kernel_release": "6.1.0", "kernel_preempt": "full"},
        "medians": [{"key": "bare", "label": "(a) bare loop wake-up", "p99": bare_p99}],
        "ratios": [{"label": "timer wake-up p99 / bare-loop p99", "median": ratio}],
        "each_run": [],
    });
    let path = dir.join(name);
    std::fs::write(&path, v.to_string()).expect("write a bench.json");
    path.display().to_string()
}

#[test]
fn two_bench_reports_compare_and_a_wrong_file_is_refused() {
    let dir = std::env::temp_dir().join(format!("armloop-compare-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = bench_json(&dir, "a.json", 50.0, 1.2);
    let b = bench_json(&dir, "b.json", 25.0, 0.6);

    let out = armloop(&["bench", "--compare", &a, &b]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = text
        .lines()
        .find(|l| l.contains("(a) bare loop wake-up"))
        .unwrap_or_else(|| panic!("no bare-loop line:\n{text}"));
    assert!(
        line.contains("50.00") && line.contains("25.00") && line.trim_end().ends_with("0.50"),
        "{line}"
    );

    let not_bench = dir.join("summary.json");
    std::fs::write(&not_bench, "{\"timing\": {}}").unwrap();
    let out = armloop(&["bench", "--compare", &a, not_bench.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("summary.json") && err.contains("not a bench.json"),
        "{err}"
    );

    let out = armloop(&["bench", "--compare", &a]);
    assert!(
        !out.status.success(),
        "--compare with one file was accepted"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
