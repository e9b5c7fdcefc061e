//! `armloop report` on a small run folder: interval logs and telemetry.csv written the way the
//! daemons write them; the table has every figure with the right counts and both PNGs exist.

use std::path::PathBuf;

fn folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armloop-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_small_run_folder_renders_a_table_and_two_plots() {
    let dir = folder("small");
    let figures = ["wakeup_latency", "execution", "round_trip"];
    let out = armloop_rt::HlogOutput::unbounded(&dir, "test");
    let mut rec = armloop_rt::IntervalRecorder::new(&figures, 1_000_000_000, out).unwrap();
    let mut csv = String::from(controller::telemetry::CSV_HEADER);
    csv.push('\n');
    for k in 0..2_500u64 {
        let t_ns = 5_000_000_000 + k * 1_000_000;
        let wake = if k == 1_000 {
            4_000_000
        } else {
            20_000 + (k % 50) * 500
        };
        rec.record(0, t_ns, wake).unwrap();
        rec.record(1, t_ns, 7_000).unwrap();
        if k % 2 == 0 {
            rec.record(2, t_ns, 1_000_000).unwrap();
        }
        let cols = controller::telemetry::CSV_HEADER.split(',').count();
        let mut row = vec!["0".to_string(); cols];
        row[0] = format!("{}", k as f64 * 1e-3);
        row[14] = format!("{}", wake as f64 / 1e3);
        row[15] = "7".to_string();
        csv += &row.join(",");
        csv.push('\n');
    }
    rec.finish().unwrap();
    std::fs::write(dir.join("telemetry.csv"), csv).unwrap();

    let r = tools::report::build(&dir).unwrap();
    let counts: Vec<(String, u64)> = r
        .rows
        .iter()
        .map(|row| (row.figure.clone(), row.q.count))
        .collect();
    assert_eq!(
        counts,
        vec![
            ("wakeup_latency".to_string(), 2_500),
            ("execution".to_string(), 2_500),
            ("round_trip".to_string(), 1_250)
        ]
    );
    let wake = &r.rows[0].q;
    assert!((wake.max - 4_000.0).abs() < 5.0, "{wake:?}");
    assert!(wake.p50 > 20.0 && wake.p50 < 50.0, "{wake:?}");
    assert_eq!(r.plots.len(), 2);
    for p in &r.plots {
        let bytes = std::fs::read(p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{}", p.display());
    }
    let text = tools::report::render(&r);
    assert!(
        text.contains("wake-up latency") && text.contains("round trip"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_folder_without_figures_says_so() {
    let dir = folder("empty");
    let e = tools::report::build(&dir).unwrap_err().to_string();
    assert!(e.contains("no timing figures"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
