//! Issue 13's bounded run folder with the real binaries: a service-mode arm (`armloop up`)
//! whose scenario sets tiny `[output]` limits tracks a trajectory started (and restarted when
//! it ends) by `armloop ctl` for about 15 s. While it runs: every stream (`telemetry.csv`, the
//! five `.hlog` files, `events.jsonl`) keeps at most `keep_files` files of at most `rotate_mb`
//! each, and both reports are rewritten (their cycle counts grow) and parse at every read.
//! After `armloop down`: each kept telemetry file starts with its header and the rows run on in
//! cycle number across the files (gaps only where releases were skipped); `events.jsonl` has
//! the start and the state changes; the provenance is right (the scenario hash is the
//! SHA-256 of the folder's `scenario.toml`, the commit that of this checkout).

use armloop_tests::service::ArmUp;
use armloop_tests::{armloop, read_json, scratch, serial, tolerant_of_host_stalls};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const ARM: &str = "arm0";
/// The limits of the test's `[output]` table.
const ROTATE_BYTES: u64 = 50_000;
const KEEP_FILES: usize = 3;
/// How long the arm runs.
const RUN: Duration = Duration::from_secs(15);
/// The streams that rotate, by the name of their newest file.
const STREAMS: [&str; 7] = [
    "telemetry.csv",
    "wakeup_latency.hlog",
    "execution.hlog",
    "sensor_to_command.hlog",
    "plant_tick_latency.hlog",
    "round_trip.hlog",
    "events.jsonl",
];

fn ctl(args: &[&str]) -> (i32, String) {
    armloop_tests::service::ctl(ARM, args)
}

/// The default scenario, tolerant of this host's stalls, with tiny rotation limits: 50 kB
/// files (about 180 telemetry rows), 2 s of age, 3 files kept, reports every 0.5 s.
fn scenario(dir: &Path) -> PathBuf {
    let text =
        std::fs::read_to_string(armloop_tests::workspace_root().join("scenarios/default.toml"))
            .expect("default.toml");
    let mut text = tolerant_of_host_stalls(&text, false);
    text.push_str(
        "\n[output]\nrotate_mb = 0.05\nrotate_s = 2.0\nkeep_files = 3\nreport_interval_s = 0.5\n",
    );
    let path = dir.join("bounded.toml");
    std::fs::write(&path, text).expect("write scenario");
    path
}

/// The stream `name.ext` a file belongs to, with its number (0 for the newest).
fn stream_of(file: &str) -> Option<(&'static str, usize)> {
    for s in STREAMS {
        if file == s {
            return Some((s, 0));
        }
        let (stem, ext) = s.rsplit_once('.').unwrap_or((s, ""));
        if let Some(n) = file
            .strip_prefix(&format!("{stem}."))
            .and_then(|r| r.strip_suffix(&format!(".{ext}")))
            .and_then(|n| n.parse::<usize>().ok())
        {
            return Some((s, n));
        }
    }
    None
}

/// Checks the folder against the limits now; returns the bytes of every stream's files.
fn check_bounded(run: &Path) -> u64 {
    let mut per_stream: BTreeMap<&str, Vec<(usize, u64)>> = BTreeMap::new();
    for e in std::fs::read_dir(run).expect("run folder").flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        let Some((stream, n)) = stream_of(&name) else {
            continue;
        };
        // A file may be deleted by a rollover between the listing and its metadata.
        let Ok(meta) = e.metadata() else { continue };
        per_stream.entry(stream).or_default().push((n, meta.len()));
    }
    let mut total = 0;
    for (stream, files) in &per_stream {
        assert!(
            files.len() <= KEEP_FILES,
            "{stream}: {} files, at most {KEEP_FILES} kept: {files:?}",
            files.len()
        );
        for (n, len) in files {
            assert!(*n < KEEP_FILES, "{stream}: file number {n} kept");
            assert!(
                *len <= ROTATE_BYTES,
                "{stream} number {n}: {len} bytes, limit {ROTATE_BYTES}"
            );
            total += len;
        }
    }
    total
}

/// Reads a report that must exist and parse (it is replaced by a rename, never half-written).
fn report(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| {
        panic!(
            "{} does not parse while the daemon runs: {e}",
            path.display()
        )
    })
}

fn git_head() -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(armloop_tests::workspace_root())
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn check_provenance(p: &serde_json::Value, scenario_sha: &str, who: &str) {
    let p = &p["provenance"];
    assert_eq!(p["scenario_sha256"], scenario_sha, "{who}: {p}");
    assert_eq!(
        p["armloop_version"],
        env!("CARGO_PKG_VERSION"),
        "{who}: {p}"
    );
    match git_head() {
        Some(head) => assert_eq!(p["git_commit"], head.as_str(), "{who}: {p}"),
        None => assert_eq!(p["git_commit"], "unknown", "{who}: {p}"),
    }
    assert!(p["git_dirty"].is_boolean(), "{who}: {p}");
    let started = p["started_utc"].as_str().unwrap_or_default();
    let b = started.as_bytes();
    assert!(
        b.len() == 24 && b[4] == b'-' && b[10] == b'T' && b[19] == b'.' && b[23] == b'Z',
        "{who}: started_utc {started} is not RFC 3339 UTC with ms"
    );
}

#[test]
fn a_service_run_folder_stays_bounded_and_its_reports_are_live() {
    let _serial = serial();
    let dir = scratch("run_folder_service");
    let run = dir.join("run");
    let sc = scenario(&dir);
    let out = armloop(&[
        "up",
        "--scenario",
        sc.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    let up = ArmUp::new(ARM, run.clone());
    assert!(
        out.status.success(),
        "armloop up failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (code, text) = ctl(&["start", "default"]);
    assert_eq!(code, 0, "{text}");

    let controller_report = run.join("controller-report.json");
    let plant_report = run.join("plant-report.json");
    let start = Instant::now();
    let mut first: Option<(f64, f64)> = None;
    let mut last = (0.0, 0.0);
    let mut restarts = 0;
    let mut most_bytes = 0;
    while start.elapsed() < RUN {
        most_bytes = most_bytes.max(check_bounded(&run));
        if controller_report.exists() && plant_report.exists() {
            let c = report(&controller_report);
            let p = report(&plant_report);
            assert_eq!(c["end_reason"], "running", "{c}");
            assert_eq!(p["driver"]["end_reason"], "running");
            let now = (
                c["cycles"].as_f64().unwrap_or(0.0),
                p["driver"]["ticks"].as_f64().unwrap_or(0.0),
            );
            first.get_or_insert(now);
            last = now;
        }
        // A trajectory that ended holds: start it again.
        let (_, status) = ctl(&["status"]);
        if status.contains("[state holding") {
            let (code, text) = ctl(&["start", "default"]);
            assert_eq!(code, 0, "{text}");
            restarts += 1;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let first = first.expect("no periodic report appeared within 15 s (every 0.5 s asked)");
    assert!(
        last.0 > first.0 && last.1 > first.1,
        "the reports were not rewritten while running: first {first:?}, last {last:?}"
    );
    let scenario_sha: String = Sha256::digest(std::fs::read(run.join("scenario.toml")).unwrap())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    check_provenance(
        &report(&controller_report),
        &scenario_sha,
        "live controller report",
    );
    check_provenance(&report(&plant_report), &scenario_sha, "live plant report");
    assert!(
        restarts >= 1,
        "the 7.3 s trajectory ended in 15 s and was restarted"
    );
    let down = armloop(&["down", ARM]);
    assert!(
        down.status.success(),
        "{}",
        String::from_utf8_lossy(&down.stderr)
    );
    drop(up);
    check_bounded(&run);
    assert!(most_bytes <= STREAMS.len() as u64 * KEEP_FILES as u64 * ROTATE_BYTES);

    // The reports at exit: complete, with the provenance.
    let c = read_json(&controller_report);
    let p = read_json(&plant_report);
    assert_ne!(c["end_reason"], "running");
    assert!(
        p["plant"]["final_q"].is_array(),
        "the truth comes at exit: {p}"
    );
    check_provenance(&c, &scenario_sha, "controller report at exit");
    check_provenance(&p, &scenario_sha, "plant report at exit");
    assert_eq!(c["rt"]["allocations_in_loop"], 0, "{}", c["rt"]);

    // Telemetry: the newest files kept, each with its header, rows contiguous across them.
    // The header of telemetry.csv (controller::telemetry::CSV_HEADER) in every file.
    let header = "t_s,cycle,q1,q2,dq1,dq2,q1_ref,q2_ref,x,y,x_ref,y_ref,tau1,tau2,wakeup_latency_us,execution_us,sensor_to_command_us,round_trip_us,sensor_seq,sensor_status,command_flags";
    let mut cycles = Vec::new();
    let kept: Vec<PathBuf> = (0..KEEP_FILES)
        .rev()
        .map(|k| run.join(armloop_rt::rotation::rotated_name("telemetry.csv", k)))
        .filter(|p| p.exists())
        .collect();
    assert_eq!(
        kept.len(),
        KEEP_FILES,
        "15 s of telemetry fill {KEEP_FILES} files of 50 kB"
    );
    for f in &kept {
        let text = std::fs::read_to_string(f).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some(header),
            "{} starts with the header",
            f.display()
        );
        for l in lines {
            let cycle: u64 = l
                .split(',')
                .nth(1)
                .and_then(|c| c.parse().ok())
                .unwrap_or_else(|| panic!("{}: a split row: {l}", f.display()));
            cycles.push(cycle);
        }
    }
    let skipped = c["timing"]["skipped_releases"].as_u64().unwrap_or(0);
    let mut gaps = 0;
    for w in cycles.windows(2) {
        assert!(w[1] > w[0], "cycles out of order: {} then {}", w[0], w[1]);
        gaps += w[1] - w[0] - 1;
    }
    assert!(
        gaps <= skipped,
        "{gaps} cycles missing between the kept rows, but only {skipped} releases were skipped: rows lost at a rollover"
    );
    assert!(cycles.len() > 300, "{} rows kept", cycles.len());

    // events.jsonl: the start request and the state changes, one JSON object a line.
    let mut kinds = Vec::new();
    for k in (0..KEEP_FILES).rev() {
        let path = run.join(armloop_rt::rotation::rotated_name("events.jsonl", k));
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        for l in text.lines() {
            let e: serde_json::Value = serde_json::from_str(l)
                .unwrap_or_else(|e| panic!("{}: not JSON ({e}): {l}", path.display()));
            assert!(e["t_ns"].as_u64().is_some_and(|t| t > 0), "{l}");
            kinds.push((
                e["source"].as_str().unwrap_or("").to_string(),
                e["kind"].as_str().unwrap_or("").to_string(),
                e["reason"].as_str().unwrap_or("").to_string(),
            ));
        }
    }
    assert!(
        kinds
            .iter()
            .any(|(s, k, _)| s == "operator" && k == "start"),
        "no start event: {kinds:?}"
    );
    assert!(
        kinds
            .iter()
            .any(|(s, k, r)| s == "controller" && k == "state" && r.contains("-> running")),
        "no state event: {kinds:?}"
    );
}
