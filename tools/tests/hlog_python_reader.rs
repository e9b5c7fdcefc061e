//! The `.hlog` files armloop writes are read by HdrHistogram's own Python log reader (PyPI
//! `hdrhistogram`, module `hdrh`) with the same interval and value counts. The package comes
//! from the tests' own Python environment (`armloop_testenv::python`: `target/pyenv/`, built on
//! first use from `tools/verify/requirements.txt`); the test fails if it cannot be provisioned.

use armloop_testenv::require_python;
use std::process::Command;

#[test]
fn hdrhistogram_python_reads_our_interval_logs() {
    let python = require_python();
    let dir = std::env::temp_dir().join(format!("armloop-hlog-py-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = armloop_rt::HlogOutput::unbounded(&dir, "python check");
    let mut rec =
        armloop_rt::IntervalRecorder::new(&["wakeup_latency"], 1_000_000_000, out).unwrap();
    for k in 0..3_500u64 {
        rec.record(0, 9_000_000_000 + k * 1_000_000, 20_000 + (k % 100) * 10)
            .unwrap();
    }
    let files = rec.finish().unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/verify_hlog.py");
    let out = Command::new(python)
        .arg(script)
        .arg(&files[0])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("4 intervals, 3500 values"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}
