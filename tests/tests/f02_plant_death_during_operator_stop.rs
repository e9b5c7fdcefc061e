//! Issue 10, finding 2, with the real daemons: the plant is killed while the controller holds
//! the arm after an operator stop (SIGUSR1). The controller must see the death at once and
//! brake, instead of holding blind for the rest of `hold_before_brake_s`.

use armloop_tests::*;
use std::process::{Command, Stdio};
use std::time::Duration;

#[test]
fn f02_plant_killed_during_an_operator_stop_hold_brakes_at_once() {
    let _s = serial();
    let dir = scratch("f02_opstop_kill");
    let scenario = default_scenario_with_arm(&dir, "f02-opstop-kill");
    let text = std::fs::read_to_string(&scenario).unwrap();
    // A hold long enough (3 s) that a blind hold and an at-once brake cannot be confused.
    let text = tolerant_of_host_stalls(&text, false).replacen(
        "[safety]\n",
        "[safety]\nhold_before_brake_s = 3.0\n",
        1,
    );
    std::fs::write(&scenario, text).unwrap();
    let run_dir = dir.join("run");
    let child = Command::new(bin("armloop"))
        .args(["run", "--scenario", scenario.to_str().unwrap()])
        .args(["--duration", "20", "--out", run_dir.to_str().unwrap()])
        .env("ARMLOOP_BIN_DIR", binaries())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start armloop");
    let plant = wait_for_child(child.id(), "plant-emulator", Duration::from_secs(60));
    let ctl = wait_for_child(child.id(), "controller", Duration::from_secs(60));
    std::thread::sleep(Duration::from_millis(1500));
    kill(ctl, libc::SIGUSR1);
    // Well inside the 3 s hold.
    std::thread::sleep(Duration::from_millis(300));
    let killed = exit_witness::sigkill_and_witness_exit(plant);
    let out = child.wait_with_output().unwrap();
    let killed_ns = killed.killed_ns;
    let exited_ns = killed.exited_ns();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let c = read_json(&run_dir.join("controller-report.json"));
    let ev = events(&c, "safety.events");
    assert!(
        ev.iter().any(|e| e.1 == "operator_stop"),
        "no operator_stop: {ev:?}\n{text}"
    );
    let stale = ev
        .iter()
        .find(|e| e.1 == "sensor_stale")
        .unwrap_or_else(|| {
            panic!("the plant died during the hold and no sensor_stale was latched: {ev:?}\n{text}")
        });
    let after_ms = (stale.0 as f64 - exited_ns as f64) / 1e6;
    // As in fault_kills.rs: 5 ms from the plant's exit (the kernel's teardown after the kill is
    // not the controller's), plus the run's own worst wake-up stall if it had one.
    let stall_ms = num(&c, "timing.wakeup_latency_us.max") / 1e3;
    let bound_ms = 5.0 + if stall_ms >= 5.0 { stall_ms } else { 0.0 };
    let teardown_ms = (exited_ns as f64 - killed_ns as f64) / 1e6;
    eprintln!(
        "sensor_stale {after_ms:.3} ms after the plant's exit, {teardown_ms:.3} ms from the kill to the exit (bound {bound_ms:.3} ms)"
    );
    assert!(
        stale.0 >= killed_ns && after_ms < bound_ms,
        "sensor_stale {after_ms:.3} ms after the plant's exit (bound {bound_ms:.3} ms)"
    );
    // The run ended braked, well before the hold would have run out (3 s after the stop).
    let csv = std::fs::read_to_string(run_dir.join("telemetry.csv")).unwrap();
    let last = csv.lines().last().unwrap();
    let flags: u32 = last.split(',').nth(20).unwrap().parse().unwrap();
    assert!(
        flags & 4 != 0 && flags & 1 == 0,
        "last command not a brake: {last}"
    );
    let held = csv
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(20) == Some("1"))
        .count();
    assert!(
        (held as u64) < num(&c, "cycles") as u64,
        "never braked: {held} enabled cycles"
    );
}
