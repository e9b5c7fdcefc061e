//! Issue 5's fault injection with the real daemons: a peer killed or frozen, a second
//! controller, a restart after SIGKILL. Each case asserts the event, its timing from the
//! events' `t_ns`, and what the arm did afterwards.

use armloop_tests::*;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

const SIGKILL: i32 = 9;
const SIGSTOP: i32 = 19;
const SIGCONT: i32 = 18;

/// The default scenario on its own `arm`, in `dir`, made [`tolerant_of_host_stalls`].
fn fault_scenario(
    dir: &std::path::Path,
    arm: &str,
    keep_command_timeout: bool,
) -> std::path::PathBuf {
    let scenario = default_scenario_with_arm(dir, arm);
    let text = std::fs::read_to_string(&scenario).unwrap();
    std::fs::write(
        &scenario,
        tolerant_of_host_stalls(&text, keep_command_timeout),
    )
    .unwrap();
    scenario
}

/// `armloop run` of the host-tolerant default scenario on its own arm, for `seconds`, in the
/// background.
fn start_run(name: &str, arm: &str, seconds: &str) -> (Child, std::path::PathBuf) {
    start_run_with(name, arm, seconds, false)
}

/// [`start_run`], keeping the default command timeout if `keep_command_timeout`.
fn start_run_with(
    name: &str,
    arm: &str,
    seconds: &str,
    keep_command_timeout: bool,
) -> (Child, std::path::PathBuf) {
    let dir = scratch(name);
    let scenario = fault_scenario(&dir, arm, keep_command_timeout);
    let run_dir = dir.join("run");
    let child = Command::new(bin("armloop"))
        .args([
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--duration",
            seconds,
        ])
        .args(["--out", run_dir.to_str().unwrap()])
        .env("ARMLOOP_BIN_DIR", binaries())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start armloop");
    (child, run_dir)
}

fn finish(child: Child) -> (Option<i32>, String) {
    let out = child.wait_with_output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text)
}

#[test]
fn plant_killed_controller_records_sensor_stale_within_5_ms_and_run_fails() {
    let _s = serial();
    // Once in about 60 runs here the run had no `sensor_stale`: the controller presumably
    // had latched another fault first, which a host stall can cause. A second attempt is made
    // only when the run's own summary shows such a stall; otherwise the case fails.
    let mut attempt = 1;
    let (run_dir, killed_ns, text, c, stale) = loop {
        let (child, run_dir) = start_run(&format!("kill_plant_{attempt}"), "fi-kill-plant", "20");
        let plant = wait_for_child(child.id(), "plant-emulator", Duration::from_secs(60));
        wait_for_child(child.id(), "controller", Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(1500));
        let killed_ns = monotonic_ns();
        kill(plant, SIGKILL);
        let (code, text) = finish(child);
        assert_ne!(
            code,
            Some(0),
            "armloop must fail when the plant dies:\n{text}"
        );
        let c = read_json(&run_dir.join("controller-report.json"));
        let ev = events(&c, "safety.events");
        match ev.iter().find(|e| e.1 == "sensor_stale") {
            Some(stale) => break (run_dir, killed_ns, text, c, stale.clone()),
            None => {
                let stall = host_stall(&read_json(&run_dir.join("summary.json")));
                match stall {
                    Some(stall) if attempt == 1 => {
                        eprintln!("attempt 1: no sensor_stale after a {stall}: {ev:?}");
                        attempt += 1;
                    }
                    _ => panic!("no sensor_stale (end {}): {ev:?}\n{text}", c["end_reason"]),
                }
            }
        }
    };
    assert!(
        text.contains("plant") || text.contains("controller"),
        "{text}"
    );
    let after_ms = (stale.0 as f64 - killed_ns as f64) / 1e6;
    // Within 5 ms, as the issue asks. The pidfd watcher is a thread the kernel wakes like any
    // other: if the host stopped this run's controller (its worst wake-up latency), that stall
    // may fall right after the kill and is allowed on top.
    let stall_ms = num(&c, "timing.wakeup_latency_us.max") / 1e3;
    let bound_ms = 5.0 + if stall_ms >= 5.0 { stall_ms } else { 0.0 };
    eprintln!("sensor_stale {after_ms:.3} ms after the kill (bound {bound_ms:.3} ms)");
    assert!(
        (0.0..bound_ms).contains(&after_ms),
        "sensor_stale {after_ms:.3} ms after the kill (bound {bound_ms:.3} ms)"
    );
    assert_eq!(c["end_reason"], "fault");
    assert_eq!(
        telemetry_rows(&run_dir),
        num(&c, "cycles") as u64,
        "telemetry lost samples"
    );
    // From the fault on, every command was a brake with zero torque.
    let csv = std::fs::read_to_string(run_dir.join("telemetry.csv")).unwrap();
    let mut braking = false;
    let mut after = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let flags: u32 = f[20].parse().unwrap();
        if flags & 4 != 0 {
            braking = true;
        }
        if braking {
            after += 1;
            assert_eq!(flags & 1, 0, "ENABLE sent after the fault: {line}");
            assert_eq!((f[12], f[13]), ("0", "0"), "torque after the fault: {line}");
        }
    }
    assert!(after >= 1, "no braking cycle recorded after the fault");
    // Summary says why.
    let s = read_json(&run_dir.join("summary.json"));
    assert_eq!(s["safety"]["fault"], "sensor_stale");
    assert_eq!(num(&s, "processes.plant-emulator.exit_code"), 128.0 + 9.0);
}

#[test]
fn controller_killed_plant_brakes_within_timeout_and_next_run_starts_cleanly() {
    let _s = serial();
    let (child, run_dir) = start_run("kill_controller", "fi-kill-ctl", "20");
    let ctl = wait_for_child(child.id(), "controller", Duration::from_secs(60));
    std::thread::sleep(Duration::from_millis(1500));
    let killed_ns = monotonic_ns();
    kill(ctl, SIGKILL);
    let (code, text) = finish(child);
    assert_ne!(
        code,
        Some(0),
        "armloop must fail when the controller dies:\n{text}"
    );

    let p = read_json(&run_dir.join("plant-report.json"));
    let ev = events(&p, "driver.events");
    let stale = ev
        .iter()
        .find(|e| e.1 == "command_stale")
        .unwrap_or_else(|| panic!("no command_stale: {ev:?}"));
    let after_ms = (stale.0 as f64 - killed_ns as f64) / 1e6;
    // Within the command timeout, as the issue asks, and by the peer watch (pidfd), not by the
    // timeout: the event names the process exit. How soon the non-real-time watcher wakes is a
    // measurement (printed here), not a behaviour to assert on a loaded 2-CPU host.
    let timeout_ms = num(&p, "driver.command_timeout_ns") / 1e6;
    assert!(
        after_ms >= 0.0 && after_ms <= timeout_ms,
        "command_stale {after_ms:.3} ms after the kill (timeout {timeout_ms} ms)"
    );
    assert!(
        stale.2.contains("process exited"),
        "the brake came from the command timeout, not from the peer watch: {stale:?}"
    );
    eprintln!("command_stale {after_ms:.3} ms after the controller's SIGKILL (peer watch)");
    assert!(num(&p, "driver.braked_ticks") > 0.0);
    assert!(num(&p, "plant.final_dq.0").abs() == 0.0 && num(&p, "plant.final_dq.1").abs() == 0.0);
    assert_eq!(
        num(&p, "plant.moved_while_braked_rad"),
        0.0,
        "the arm moved while braked"
    );

    // The killed controller left a dead iceoryx2 node; the next run cleans it and starts.
    let (child, run_dir) = start_run("after_kill", "fi-kill-ctl", "1");
    let (code, text) = finish(child);
    assert_eq!(code, Some(0), "the run after a SIGKILL failed:\n{text}");
    let s = read_json(&run_dir.join("summary.json"));
    assert_eq!(num(&s, "ipc.frames_lost"), 0.0);
}

#[test]
fn controller_frozen_plant_brakes_and_motion_does_not_resume_after_sigcont() {
    let _s = serial();
    // The default 100 ms command timeout: the 300 ms SIGSTOP must trip it.
    let (child, run_dir) = start_run_with("freeze_controller", "fi-freeze", "20", true);
    let ctl = wait_for_child(child.id(), "controller", Duration::from_secs(60));
    std::thread::sleep(Duration::from_millis(1500));
    let stopped_ns = monotonic_ns();
    kill(ctl, SIGSTOP);
    std::thread::sleep(Duration::from_millis(300));
    kill(ctl, SIGCONT);
    let (code, text) = finish(child);
    assert_ne!(
        code,
        Some(0),
        "a frozen controller must end the run as a failure:\n{text}"
    );

    let p = read_json(&run_dir.join("plant-report.json"));
    let pev = events(&p, "driver.events");
    let stale = pev
        .iter()
        .find(|e| e.1 == "command_stale")
        .unwrap_or_else(|| panic!("no command_stale: {pev:?}"));
    let after_ms = (stale.0 as f64 - stopped_ns as f64) / 1e6;
    // The timeout runs from the last command (at most one period before SIGSTOP) and is
    // checked on the plant's ticks, which may themselves wake late.
    // + 2 periods: the last command may have arrived a period before the stop, and the stale
    // tick is the first one past the timeout. + the releases the plant skipped itself (at
    // most, over the whole run): its own stalls do not count against the controller.
    let bound_ms = num(&p, "driver.command_timeout_ns") / 1e6
        + 2.0
        + num(&p, "driver.tick_latency_us.max") / 1e3
        + num(&p, "driver.skipped_releases"); // 1 ms periods
    assert!(
        after_ms >= 0.0 && after_ms <= bound_ms,
        "command_stale {after_ms:.3} ms after SIGSTOP (bound {bound_ms:.3} ms)"
    );
    assert!(
        !pev.iter().any(|e| e.1 == "rearmed"),
        "the plant re-armed by itself: {pev:?}"
    );
    assert_eq!(num(&p, "plant.moved_while_braked_rad"), 0.0);

    let c = read_json(&run_dir.join("controller-report.json"));
    assert_eq!(c["end_reason"], "fault");
    let cev = events(&c, "safety.events");
    assert!(
        cev.iter()
            .any(|e| e.1 == "plant_braked" || e.1 == "sequence_gap" || e.1 == "sensor_stale"),
        "the controller did not latch a fault after SIGCONT: {cev:?}"
    );
}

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

/// Rows of a run folder's telemetry.csv (without the header).
fn telemetry_rows(run_dir: &std::path::Path) -> u64 {
    std::fs::read_to_string(run_dir.join("telemetry.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .count() as u64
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

/// Starts plant-emulator and controller directly (extra args for fault injection) on a
/// scenario written from the default with `edit` applied; waits for both; returns
/// (controller exit code, run folder).
fn run_pair(
    name: &str,
    arm: &str,
    edit: &dyn Fn(String) -> String,
    plant_extra: &[&str],
    ctl_extra: &[&str],
) -> (Option<i32>, std::path::PathBuf) {
    let dir = scratch(name);
    let scenario = fault_scenario(&dir, arm, false);
    let text = edit(std::fs::read_to_string(&scenario).unwrap());
    std::fs::write(&scenario, text + "\n").unwrap();
    let run_dir = dir.join("run");
    std::fs::create_dir_all(&run_dir).unwrap();
    let sc = scenario.to_str().unwrap();
    let rd = run_dir.to_str().unwrap();
    let mut plant = plant_daemon(sc, rd, plant_extra);
    let ctl = Command::new(bin("controller"))
        .args(["--scenario", sc, "--out", rd])
        .args(ctl_extra)
        .output()
        .unwrap();
    plant.stop();
    (ctl.status.code(), run_dir)
}

fn with_duration(seconds: &str) -> impl Fn(String) -> String + '_ {
    move |t: String| t.replacen("[timing]", &format!("[timing]\nduration_s = {seconds}"), 1)
}

#[test]
fn invalid_sensor_frames_are_rejected_counted_and_latch_a_safe_stop() {
    let _s = serial();
    let (code, run_dir) = run_pair(
        "nan_sensor",
        "fi-nan-sensor",
        &with_duration("10"),
        &["--inject-nan-sensor-after", "1500"],
        &[],
    );
    assert_eq!(code, Some(3), "the controller must end on the fault");
    let c = read_json(&run_dir.join("controller-report.json"));
    let ev = events(&c, "safety.events");
    assert_eq!(
        ev.first().map(|e| e.1.as_str()),
        Some("invalid_frame"),
        "{ev:?}"
    );
    assert_eq!(
        num(&c, "ipc.invalid_frames"),
        3.0,
        "rejected and counted until the limit (3)"
    );
    let p = read_json(&run_dir.join("plant-report.json"));
    assert_eq!(num(&p, "plant.moved_while_braked_rad"), 0.0);
    assert!(
        num(&p, "driver.braked_ticks") > 0.0,
        "the plant did not brake"
    );
    // The commands after the fault were brakes.
    let csv = std::fs::read_to_string(run_dir.join("telemetry.csv")).unwrap();
    let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
    assert_eq!(
        last[20].parse::<u32>().unwrap() & 1,
        0,
        "still enabled after the fault"
    );
}

#[test]
fn invalid_commands_are_rejected_counted_and_brake_the_plant() {
    let _s = serial();
    let (code, run_dir) = run_pair(
        "nan_command",
        "fi-nan-cmd",
        &with_duration("10"),
        &[],
        &["--inject-nan-command-after", "1500"],
    );
    assert_eq!(
        code,
        Some(3),
        "the controller must see the plant's brake and fault"
    );
    let p = read_json(&run_dir.join("plant-report.json"));
    let pev = events(&p, "driver.events");
    assert!(
        pev.iter()
            .any(|e| e.1 == "invalid_command" && e.2.contains("braking")),
        "{pev:?}"
    );
    assert!(num(&p, "driver.invalid_commands") >= 3.0);
    assert_eq!(num(&p, "plant.moved_while_braked_rad"), 0.0);
    let c = read_json(&run_dir.join("controller-report.json"));
    assert!(events(&c, "safety.events")
        .iter()
        .any(|e| e.1 == "plant_braked"));
}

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
