//! Fault injection with the real daemons (issue 5, findings of issue 10): a peer killed or
//! frozen, and a restart after SIGKILL. Each case asserts the event, its timing from the
//! events' `t_ns`, and from the plant's own truth what the arm did afterwards.

use armloop_tests::*;
use fault_rig::*;

use std::time::Duration;

mod fault_rig;

#[test]
fn plant_killed_controller_records_sensor_stale_within_5_ms_and_run_fails() {
    let _s = serial();
    // Once in about 60 runs here the run had no `sensor_stale`: the controller presumably
    // had latched another fault first, which a host stall can cause. A second attempt is made
    // only when the run's own summary shows such a stall; otherwise the case fails.
    let mut attempt = 1;
    let (run_dir, killed, text, c, stale, host_stall_ns) = loop {
        let (child, run_dir) = start_run(&format!("kill_plant_{attempt}"), "fi-kill-plant", "20");
        let plant = wait_for_child(child.id(), "plant-emulator", Duration::from_secs(60));
        wait_for_child(child.id(), "controller", Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(1500));
        let witness = stall_witness::StallWitness::start();
        let killed = exit_witness::sigkill_and_witness_exit(plant);
        let (code, text) = finish(child);
        let killed = (killed.killed_ns, killed.exited_ns());
        assert_ne!(
            code,
            Some(0),
            "armloop must fail when the plant dies:\n{text}"
        );
        let c = read_json(&run_dir.join("controller-report.json"));
        let ev = events(&c, "safety.events");
        match ev.iter().find(|e| e.1 == "sensor_stale") {
            Some(stale) => {
                let host_ns = witness.longest_in(killed.1, stale.0);
                break (run_dir, killed, text, c, stale.clone(), host_ns);
            }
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
    let (killed_ns, exited_ns) = killed;
    let teardown_ms = (exited_ns as f64 - killed_ns as f64) / 1e6;
    let after_ms = (stale.0 as f64 - exited_ns as f64) / 1e6;
    // Within 5 ms of the plant's death becoming observable (its pidfd readable), as the issue
    // asks of the controller. The kernel's teardown of the killed process comes before that and
    // is not the controller's doing (milliseconds on a VM for the memory-locked plant: printed
    // below, figures in README "Safety"); measured from the kill, a CI run once failed at 5.056 ms with no stall seen. The pidfd
    // watcher is a thread the kernel wakes like any other: if the host stopped this run's
    // controller (its worst wake-up latency), that stall may fall right after the exit and is
    // allowed on top; so is a stall of 1 ms or more of any CPU between the exit and the event,
    // seen by the test's own witness threads (once here the event came 5.66 ms after the kill
    // while the loop's own worst wake-up was under 5 ms: the vCPU stopped was presumably the
    // watcher's). Without a stall seen, a slow reaction fails; so does a death noticed only by
    // the 1 s stale-frame limit of this scenario.
    let stall_ms = num(&c, "timing.wakeup_latency_us.max") / 1e3;
    let host_ms = host_stall_ns as f64 / 1e6;
    let loop_stall_ms = if stall_ms >= 5.0 { stall_ms } else { 0.0 };
    let allowed_ms = loop_stall_ms.max(if host_ms >= 1.0 { host_ms } else { 0.0 });
    let bound_ms = 5.0 + allowed_ms;
    eprintln!(
        "sensor_stale {after_ms:.3} ms after the plant's exit, {teardown_ms:.3} ms from the kill to the exit (bound {bound_ms:.3} ms; host stall seen {host_ms:.3} ms)"
    );
    assert!(
        stale.0 >= killed_ns && after_ms < bound_ms,
        "sensor_stale {after_ms:.3} ms after the plant's exit (bound {bound_ms:.3} ms; exit {teardown_ms:.3} ms after the kill)"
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
