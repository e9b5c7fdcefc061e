//! Issue 15: a run folder's `.hlog` files read by HdrHistogram's own Java tool as it is
//! usually run, `HistogramLogProcessor -i FILE -outputValueUnitRatio 1000` with no `-tag`
//! (Debian's `libhdrhistogram-java` and a headless JRE, installed by the test when missing):
//! every file of a short `armloop run` reads whole (the count the tool prints equals
//! `summary.json`'s), and the whole file's p99 in the tool's own interval table (`-csv -o`)
//! agrees with `summary.json`'s within 2 %.

use armloop_tests::{read_json, run_default_tolerant, scratch, serial};
use std::path::Path;
use std::process::Command;

/// Debian's jar (`libhdrhistogram-java`): the package installs the versioned jar and this link.
const JAR: &str = "/usr/share/java/hdrhistogram.jar";
const TOOL: &str = "org.HdrHistogram.HistogramLogProcessor";

fn have_java() -> bool {
    Command::new("java")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Runs the tool on `file` with `extra` arguments after `-i FILE -outputValueUnitRatio 1000`
/// (values then in µs) and returns what it printed; it must succeed without an exception.
fn process(file: &Path, extra: &[&str]) -> String {
    let out = Command::new("java")
        .args(["-cp", JAR, TOOL, "-i"])
        .arg(file)
        .args(["-outputValueUnitRatio", "1000"])
        .args(extra)
        .output()
        .expect("start java");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && !stderr.contains("Exception") && !stdout.contains("Exception"),
        "HistogramLogProcessor -i {} {extra:?} failed ({}):\n{stderr}\n{stdout}",
        file.display(),
        out.status
    );
    stdout
}

/// The `Total count` of the whole-file distribution the tool prints by default
/// (`#[Max = ..., Total count = N]`).
fn total_count(distribution: &str) -> u64 {
    let line = distribution
        .lines()
        .find(|l| l.contains("Total count"))
        .unwrap_or_else(|| panic!("no `Total count` line in:\n{distribution}"));
    let n = line
        .rsplit('=')
        .next()
        .map(|v| v.trim().trim_end_matches(']').trim())
        .unwrap_or_default();
    n.parse()
        .unwrap_or_else(|e| panic!("Total count {n:?} in {line:?}: {e}"))
}

/// The whole file's p99 from the tool's CSV interval table (`-csv -o FILE`): the `Total_99%`
/// column of its last line (the totals accumulate over every interval read).
fn total_p99(csv: &str) -> f64 {
    let mut rows = csv
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let header: Vec<&str> = rows
        .next()
        .expect("the CSV has no header")
        .split(',')
        .map(|h| h.trim().trim_matches('"'))
        .collect();
    let col = header
        .iter()
        .position(|h| *h == "Total_99%")
        .unwrap_or_else(|| panic!("no Total_99% column in {header:?}"));
    let last = rows.next_back().expect("the CSV has no interval");
    let field = last.split(',').nth(col).unwrap_or_default().trim();
    field
        .parse()
        .unwrap_or_else(|e| panic!("Total_99% {field:?} of {last:?}: {e}"))
}

#[test]
fn the_java_histogram_log_processor_reads_every_hlog_without_a_tag() {
    armloop_testenv::apt::ensure(
        "the Java HdrHistogram tools",
        "default-jre-headless",
        have_java,
    )
    .expect("a Java runtime is needed");
    armloop_testenv::apt::ensure(
        "HdrHistogram's HistogramLogProcessor",
        "libhdrhistogram-java",
        || Path::new(JAR).is_file(),
    )
    .expect("libhdrhistogram-java is needed");
    let _serial = serial();
    let dir = scratch("hlog_java");
    let run = run_default_tolerant(&dir, "run", &[], 3);
    let summary = read_json(&run.join("summary.json"));
    let mut files: Vec<_> = std::fs::read_dir(&run)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "hlog"))
        .collect();
    files.sort();
    let stems: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().to_string())
        .collect();
    for want in [
        "wakeup_latency",
        "execution",
        "round_trip",
        "plant_tick_latency",
    ] {
        assert!(
            stems.iter().any(|s| s == want),
            "no {want}.hlog in {stems:?}"
        );
    }
    for (file, stem) in files.iter().zip(&stems) {
        let key = format!("{stem}_us");
        let ours = &summary["timing"][&key];
        let (p99, count) = (ours["p99"].as_f64(), ours["count"].as_u64());
        let (Some(p99), Some(count)) = (p99, count) else {
            panic!("summary.json has no timing.{key}.p99 and .count: {ours}");
        };
        // As usually run: the whole file's distribution, every value read.
        let read = total_count(&process(file, &[]));
        assert_eq!(
            read, count,
            "{stem}.hlog: the tool read {read} values, summary.json counts {count}"
        );
        // Its interval table, for the p99 of everything read.
        let csv = dir.join(format!("{stem}.csv"));
        process(file, &["-csv", "-o", csv.to_str().unwrap()]);
        let tool = total_p99(&std::fs::read_to_string(&csv).expect("read the tool's CSV"));
        assert!(
            (tool - p99).abs() <= 0.02 * p99,
            "{stem}.hlog: HistogramLogProcessor's p99 {tool} µs, summary.json's {p99} µs"
        );
    }
}
