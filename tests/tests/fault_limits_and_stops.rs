//! Fault injection with the real daemons: a torque limit and a deadline budget latch their
//! faults; the operator's stop holds then brakes; a latched plant stays braked until re-armed.

use armloop_tests::*;
use fault_rig::*;
use std::process::{Command, Stdio};
use std::time::Duration;

mod fault_rig;

#[test]
fn a_torque_limit_and_a_deadline_budget_latch_their_faults() {
    let _s = serial();
    for (label, edit, kind) in [
        ("tau_limit", "tau_max = [5.0, 5.0]", "limit_exceeded"),
        ("deadline", "deadline_budget_us = 500", "deadline_fault"),
    ] {
        let replacement = match label {
            "tau_limit" => "tau_max = [0.05, 0.05]",
            _ => "deadline_budget_us = 1",
        };
        let e = move |t: String| with_duration("10")(t.replacen(edit, replacement, 1));
        let (code, run_dir) = run_pair(label, "fi-limits", &e, &[], &[]);
        assert_eq!(code, Some(3), "{label}");
        let c = read_json(&run_dir.join("controller-report.json"));
        let ev = events(&c, "safety.events");
        assert_eq!(
            ev.first().map(|e| e.1.as_str()),
            Some(kind),
            "{label}: {ev:?}"
        );
        assert_eq!(c["safety"]["fault"], kind, "{label}");
        let p = read_json(&run_dir.join("plant-report.json"));
        assert_eq!(num(&p, "plant.moved_while_braked_rad"), 0.0, "{label}");
        assert!(
            num(&p, "driver.braked_ticks") > 0.0,
            "{label}: the plant did not brake"
        );
    }
}

#[test]
fn operator_stop_holds_then_brakes_and_is_reported() {
    let _s = serial();
    let (child, run_dir) = start_run("operator_stop", "fi-opstop", "20");
    let ctl = wait_for_child(child.id(), "controller", Duration::from_secs(60));
    std::thread::sleep(Duration::from_millis(1500));
    let stop_ns = monotonic_ns();
    kill(ctl, 10); // SIGUSR1
    let (code, text) = finish(child);
    assert_ne!(code, Some(0), "{text}");
    let c = read_json(&run_dir.join("controller-report.json"));
    let ev = events(&c, "safety.events");
    let op = ev
        .iter()
        .find(|e| e.1 == "operator_stop")
        .unwrap_or_else(|| panic!("{ev:?}"));
    assert!(
        ((op.0 as f64 - stop_ns as f64) / 1e6) < 5.0,
        "operator_stop late"
    );
    // The controlled stop: about 0.1 s of hold (ENABLE), then BRAKE until the end.
    let csv = std::fs::read_to_string(run_dir.join("telemetry.csv")).unwrap();
    let flags: Vec<u32> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(20).unwrap().parse().unwrap())
        .collect();
    let first_brake = flags.iter().position(|f| f & 4 != 0).expect("never braked");
    assert!(
        flags[first_brake..].iter().all(|f| f & 1 == 0),
        "enabled again after the brake"
    );
    let p = read_json(&run_dir.join("plant-report.json"));
    assert_eq!(num(&p, "plant.moved_while_braked_rad"), 0.0);
    assert!(num(&p, "driver.braked_ticks") > 0.0);
}

#[test]
fn a_latched_plant_stays_braked_until_a_controller_rearms_it() {
    let _s = serial();
    let dir = scratch("rearm");
    let scenario = fault_scenario(&dir, "fi-rearm", false);
    let text = std::fs::read_to_string(&scenario).unwrap().replacen(
        "[timing]",
        "[timing]\nduration_s = 2.0",
        1,
    );
    std::fs::write(&scenario, text).unwrap();
    let sc = scenario.to_str().unwrap();
    let plant_dir = dir.join("plant");
    std::fs::create_dir_all(&plant_dir).unwrap();
    let mut plant = plant_daemon(sc, plant_dir.to_str().unwrap(), &[]);
    // Controller 1 is killed during the trajectory's 1 s hold (so that the arm stays at the
    // start point the next controller begins from): the plant latches its brake.
    let mut first = Daemon(
        Command::new(bin("controller"))
            .args(["--scenario", sc])
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    std::thread::sleep(Duration::from_millis(600));
    kill(first.id(), SIGKILL);
    first.0.wait().unwrap();
    std::thread::sleep(Duration::from_millis(100));
    // Controller 2 does not re-arm: the plant stays braked and the controller faults.
    let second = Command::new(bin("controller"))
        .args(["--scenario", sc])
        .output()
        .unwrap();
    assert_eq!(
        second.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&second.stderr)
    );
    // Controller 3 re-arms explicitly and completes its run.
    let out3 = dir.join("third");
    std::fs::create_dir_all(&out3).unwrap();
    let third = Command::new(bin("controller"))
        .args(["--scenario", sc, "--rearm", "--out", out3.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(
        third.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&third.stderr)
    );
    plant.stop();
    let p = read_json(&plant_dir.join("plant-report.json"));
    let kinds: Vec<String> = events(&p, "driver.events")
        .into_iter()
        .map(|e| e.1)
        .collect();
    assert_eq!(
        kinds.first().map(String::as_str),
        Some("command_stale"),
        "{kinds:?}"
    );
    assert_eq!(
        kinds.iter().filter(|k| *k == "rearmed").count(),
        1,
        "{kinds:?}"
    );
    let c3 = read_json(&out3.join("controller-report.json"));
    assert_eq!(c3["end_reason"], "completed");
    assert!(num(&c3, "tracking.rms_error_m") < 2e-3);
}
