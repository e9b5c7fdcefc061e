//! The plant's driver loop allocates nothing on the system heap after start-up, proven like
//! the controller's: the real `plant-emulator` binary (counting allocator, iceoryx2's
//! per-sample state served from the preallocated pool) serves a real controller through
//! `armloop run`, in both trigger modes, and reports `driver.allocations_in_loop` = 0 — but for
//! the few that iceoryx2's sensor-event notifier makes when the controller's listener attaches
//! (sensor trigger only; reported apart, and bounded here so that a per-tick allocation fails).

use armloop_tests::{armloop, num, read_json, scratch, serial, tolerant_of_host_stalls};

/// A short run of the default scenario with `trigger`; the plant report.
fn plant_report(name: &str, trigger: &str) -> serde_json::Value {
    let dir = scratch(name);
    let text =
        std::fs::read_to_string(armloop_tests::workspace_root().join("scenarios/default.toml"))
            .expect("cannot read scenarios/default.toml");
    let text = tolerant_of_host_stalls(&text, false)
        .replacen(
            "trigger = \"timer\"",
            &format!("trigger = \"{trigger}\""),
            1,
        )
        .replacen("arm_name = \"arm0\"", &format!("arm_name = \"{name}\""), 1);
    let scenario = dir.join("scenario.toml");
    std::fs::write(&scenario, text).expect("cannot write the scenario");
    let run_dir = dir.join("run");
    let out = armloop(&[
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--duration",
        "2",
        "--out",
        run_dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "armloop run failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    read_json(&run_dir.join("plant-report.json"))
}

fn assert_no_heap_in_loop(p: &serde_json::Value, trigger: &str) {
    assert_eq!(p["driver"]["trigger"], trigger);
    assert!(
        num(p, "driver.ticks") > 1000.0,
        "the loop ran: {}",
        p["driver"]
    );
    assert!(
        p["driver"]["allocations_in_loop"].is_number(),
        "the plant binary counts its loop's allocations: {}",
        p["driver"]
    );
    let on_change = num(p, "driver.allocations_on_listener_change");
    assert_eq!(
        num(p, "driver.allocations_in_loop") - on_change,
        0.0,
        "{trigger} trigger: the plant's loop allocated on the system heap"
    );
    // A listener attaching and leaving (the controller's start and end) costs a handful of
    // allocations each; thousands of ticks ran, so a per-tick allocation would show here.
    assert!(on_change <= 16.0, "{trigger} trigger: {}", p["driver"]);
    if trigger == "timer" {
        assert_eq!(on_change, 0.0, "no sensor events in timer mode");
    }
    // The pool really served the loop (iceoryx2 allocates per sample sent), so the count above
    // is of a loop that sent frames, through the counting allocator.
    assert!(
        num(p, "driver.pool_allocations_in_loop") >= num(p, "driver.sensor_frames"),
        "{}",
        p["driver"]
    );
}

#[test]
fn the_plant_loop_allocates_nothing_with_the_timer_trigger() {
    let _s = serial();
    let p = plant_report("plant-no-alloc-timer", "timer");
    assert_no_heap_in_loop(&p, "timer");
}

#[test]
fn the_plant_loop_allocates_nothing_with_the_sensor_trigger() {
    let _s = serial();
    let p = plant_report("plant-no-alloc-sensor", "sensor");
    assert_no_heap_in_loop(&p, "sensor");
}
