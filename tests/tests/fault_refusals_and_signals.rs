//! Fault injection with the real daemons: a second controller is refused naming the running
//! one; SIGTERM and SIGINT end both daemons with their reports and no lost sample.

use armloop_tests::*;
use fault_rig::*;
use std::process::Command;
use std::time::Duration;

mod fault_rig;

#[test]
fn a_second_controller_is_refused_naming_the_running_one() {
    let _s = serial();
    let (child, run_dir) = start_run("second_controller", "fi-second", "4");
    let first = wait_for_child(child.id(), "controller", Duration::from_secs(60));
    std::thread::sleep(Duration::from_millis(800));
    let scenario = run_dir.join("scenario.toml");
    let out = Command::new(bin("controller"))
        .args(["--scenario", scenario.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("controller/fi-second (pid {first})")),
        "the refusal does not name the running controller: {stderr}"
    );
    // And a second launcher for the same arm is refused before it starts anything.
    let again = armloop(&[
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        run_dir.join("x").to_str().unwrap(),
    ]);
    let again_err = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(2), "{again_err}");
    assert!(
        again_err.contains("fi-second") && again_err.contains("pid"),
        "{again_err}"
    );
    // The running pair was not disturbed.
    let (code, text) = finish(child);
    assert_eq!(code, Some(0), "{text}");
    let s = read_json(&run_dir.join("summary.json"));
    assert!(
        s["safety"]["events"].as_array().unwrap().is_empty(),
        "{}",
        s["safety"]["events"]
    );
    assert_eq!(num(&s, "ipc.frames_lost"), 0.0);
}

#[test]
fn sigterm_and_sigint_end_both_daemons_with_reports_and_no_lost_sample() {
    let _s = serial();
    for (label, sig, to_launcher) in [("sigterm", 15, true), ("sigint_controller", 2, false)] {
        let (child, run_dir) = start_run(label, "fi-signal", "20");
        let ctl = wait_for_child(child.id(), "controller", Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(1200));
        kill(if to_launcher { child.id() } else { ctl }, sig);
        let (code, text) = finish(child);
        assert_ne!(
            code,
            Some(0),
            "{label}: an interrupted run is not a success:\n{text}"
        );
        let c = read_json(&run_dir.join("controller-report.json"));
        let p = read_json(&run_dir.join("plant-report.json"));
        assert_eq!(c["end_reason"], "terminated", "{label}");
        assert_eq!(p["driver"]["end_reason"], "terminated", "{label}");
        let cycles = num(&c, "cycles") as u64;
        assert!(
            cycles > 500,
            "{label}: only {cycles} cycles before the signal"
        );
        assert_eq!(
            telemetry_rows(&run_dir),
            cycles,
            "{label}: telemetry lost samples"
        );
        assert_eq!(num(&c, "ipc.telemetry_dropped"), 0.0, "{label}");
        assert!(
            run_dir.join("summary.json").is_file(),
            "{label}: no summary"
        );
    }
}
