//! Issue 2's walking skeleton, end to end: `armloop run` starts the real `controller` and
//! `plant-emulator` as two processes over iceoryx2 shared memory and completes the default
//! trajectory; its run folder holds what the issue promises.

use armloop_tests::{armloop, bin, binaries, host_stall, num, read_json, scratch, serial};
use std::collections::BTreeSet;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Names (`comm`) of the live children of `pid`, from /proc.
fn children_of(pid: u32) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return names;
    };
    for e in entries.flatten() {
        let stat = std::fs::read_to_string(e.path().join("stat")).unwrap_or_default();
        // pid (comm) state ppid ...
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let comm = &stat[open + 1..close];
        let ppid: u32 = stat[close + 2..]
            .split_whitespace()
            .nth(1)
            .and_then(|s| s.parse().ok())
            .unwrap_or(0);
        if ppid == pid {
            names.insert(comm.to_string());
        }
    }
    names
}

/// One `armloop run` of the default scenario into `scratch(name)/run`: the run folder, the
/// names of the launcher's children seen while it ran, and its output.
fn default_run(name: &str) -> (std::path::PathBuf, BTreeSet<String>, std::process::Output) {
    let dir = scratch(name);
    let run_dir = dir.join("run");
    let mut child = Command::new(bin("armloop"))
        .args(["run", "--out", run_dir.to_str().unwrap()])
        .env("ARMLOOP_BIN_DIR", binaries())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start armloop");

    // While it runs, the launcher's children are the two daemons, as separate processes.
    let mut seen = BTreeSet::new();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(60) {
        seen.extend(children_of(child.id()));
        if seen.contains("controller") && seen.contains("plant-emulator") {
            break;
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    (run_dir, seen, child.wait_with_output().unwrap())
}

#[test]
fn default_run_completes_one_trajectory_with_two_live_daemons() {
    let _serial = serial();
    // The real defaults, which a hypervisor stall of ~100 ms (README, Timing) can trip: a run
    // that failed is tried again, at most three times, only if its own timing shows the stall.
    let mut attempt = 1;
    let (run_dir, seen, stdout, s) = loop {
        let (run_dir, seen, out) = default_run(&format!("default_run_{attempt}"));
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let summary = run_dir.join("summary.json");
        let stall = summary
            .is_file()
            .then(|| host_stall(&read_json(&summary)))
            .flatten();
        if !out.status.success() && attempt < 3 {
            if let Some(stall) = stall {
                eprintln!("attempt {attempt} failed after a {stall}; again:\n{stdout}\n{stderr}");
                attempt += 1;
                continue;
            }
        }
        assert!(
            out.status.success(),
            "armloop run failed:\n{stdout}\n{stderr}"
        );
        let s = read_json(&summary);
        break (run_dir, seen, stdout, s);
    };
    assert!(
        seen.contains("controller") && seen.contains("plant-emulator"),
        "expected live children `controller` and `plant-emulator`, saw {seen:?}"
    );

    for key in [
        "law",
        "period_us",
        "cycles",
        "tracking.rms_error_m",
        "tracking.max_error_m",
        "tracking.x_err_mean_m",
        "tracking.y_err_mean_m",
        "tracking.x_std_m",
        "tracking.y_std_m",
        "timing.wakeup_latency_us.p50",
        "timing.wakeup_latency_us.p99",
        "timing.wakeup_latency_us.p999",
        "timing.wakeup_latency_us.max",
        "timing.execution_us.p50",
        "timing.execution_us.p999",
        "timing.round_trip_us.p99",
        "timing.round_trip_us.max",
        "timing.deadline_misses",
        "timing.skipped_releases",
        "ipc.sensor_frames",
        "ipc.command_frames",
        "ipc.frames_lost",
        "rt.policy",
        "rt.priority",
        "rt.cpu",
        "rt.memory_locked",
        "rt.kernel_preempt",
        "safety.events",
    ] {
        let mut cur = &s;
        for k in key.split('.') {
            cur = cur
                .get(k)
                .unwrap_or_else(|| panic!("summary.json lacks `{key}`"));
        }
    }
    assert_eq!(s["law"], "method1");
    assert_eq!(num(&s, "period_us"), 1000.0);
    assert_eq!(num(&s, "ipc.frames_lost"), 0.0, "{s:#}");
    let rms = num(&s, "tracking.rms_error_m");
    assert!(
        rms > 0.0 && rms < 2e-3,
        "RMS tracking error {rms} m, want < 2 mm"
    );
    // One whole trajectory: 1 s hold + 2 pi s at 1 kHz; skipped releases are not cycles.
    let cycles = num(&s, "cycles");
    let skipped = num(&s, "timing.skipped_releases");
    assert_eq!(
        cycles + skipped,
        7283.0,
        "cycles {cycles} + skipped {skipped}"
    );
    assert_eq!(s["end_reason"], "completed");
    assert_eq!(
        num(&s, "rt.allocations_in_loop"),
        0.0,
        "the loop allocated from the heap"
    );
    let pc = num(&s, "processes.controller.pid");
    let pp = num(&s, "processes.plant-emulator.pid");
    assert_ne!(pc, pp);
    assert_eq!(num(&s, "processes.controller.exit_code"), 0.0);
    assert_eq!(num(&s, "processes.plant-emulator.exit_code"), 0.0);
    assert!(num(&s, "ipc.sensor_frames") > 0.95 * cycles);
    assert!(
        s["safety"]["events"].as_array().unwrap().is_empty(),
        "the default run has no safety events: {}",
        s["safety"]["events"]
    );

    // telemetry.csv: one row per cycle with the promised columns.
    let csv = std::fs::read_to_string(run_dir.join("telemetry.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t_s", "q1", "q2", "dq1", "dq2", "x", "y", "x_ref", "y_ref", "tau1", "tau2",
    ] {
        assert!(header.contains(&col), "telemetry.csv lacks column {col}");
    }
    assert_eq!(lines.count() as f64, cycles);
    // The resolved scenario and both daemons' reports are there.
    for f in [
        "scenario.toml",
        "controller-report.json",
        "plant-report.json",
    ] {
        assert!(run_dir.join(f).is_file(), "{f} missing");
    }
    let plant = read_json(&run_dir.join("plant-report.json"));
    assert_eq!(num(&plant, "driver.command_frames_lost"), 0.0);
    // The time defaults at 1 kHz: 50 ms of sensor silence, a 50 ms command timeout.
    let ctl = read_json(&run_dir.join("controller-report.json"));
    assert_eq!(num(&ctl, "safety.sensor_stale_cycles"), 50.0);
    assert_eq!(num(&plant, "driver.command_timeout_ns"), 50e6);
    assert!(
        stdout.contains("tracking"),
        "no summary for a person:\n{stdout}"
    );
}

#[test]
fn a_bad_scenario_gets_one_clear_error_and_starts_nothing() {
    let _serial = serial();
    let dir = scratch("bad_scenario");
    let good =
        std::fs::read_to_string(armloop_tests::workspace_root().join("scenarios/default.toml"))
            .unwrap();
    let cases = [
        ("period0.toml", good.replacen("period_us = 1000", "period_us = 0", 1), "timing.period_us"),
        ("unknown.toml", good.replacen("[timing]", "[timing]\nperiod_ms = 1", 1), "period_ms"),
        (
            "unreachable.toml",
            good.replacen("center = [0.18, 0.06]", "center = [0.5, 0.06]", 1),
            "trajectory",
        ),
        (
            "negmass.toml",
            good.replacen(
                "arm = \"builtin:microbox\"",
                "[arm]\nname = \"x\"\ngravity = 0.0\n[[arm.link]]\nlength = 0.12\nmass = -0.1\ncom = 0.12\ninertia = 0.0\ndamping = 0.0\n[[arm.link]]\nlength = 0.12\nmass = 0.1\ncom = 0.12\ninertia = 0.0\ndamping = 0.0\n",
                1,
            ),
            "mass",
        ),
    ];
    for (name, text, field) in cases {
        // An inline [arm] table must come after the top-level keys: move it to the end.
        let text = if text.contains("[arm]") {
            let (head, arm) = text.split_at(text.find("[arm]").unwrap());
            let (arm, rest) = arm.split_at(arm.find("\n[timing]").unwrap());
            format!("{head}{rest}\n{arm}")
        } else {
            text
        };
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let run_dir = dir.join(format!("{name}.run"));
        let out = armloop(&[
            "run",
            "--scenario",
            path.to_str().unwrap(),
            "--out",
            run_dir.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(
            stderr.contains(name),
            "{name}: the error does not name the file: {stderr}"
        );
        assert!(
            stderr.contains(field),
            "{name}: the error does not name `{field}`: {stderr}"
        );
        assert_eq!(
            stderr.lines().count(),
            1,
            "{name}: one error line expected: {stderr}"
        );
        assert!(
            !run_dir.exists(),
            "{name}: a run folder was created for a bad scenario"
        );
    }
}
