//! The plant's driver loop allocates nothing on the system heap after start-up, proven like
//! the controller's: the real `plant-emulator` binary (counting allocator, iceoryx2's
//! per-sample state served from the preallocated pool) serves a real controller through
//! `armloop run`, in both trigger modes, and reports `driver.allocations_in_loop` = 0 — but for
//! the few that iceoryx2's sensor-event notifier makes when the controller's listener attaches
//! (sensor trigger only; reported apart, and bounded here so that a per-tick allocation fails).

use armloop_tests::{num, read_json, run_default_tolerant, scratch, serial};

/// A short run of the default scenario with `trigger`; the plant report.
fn plant_report(name: &str, trigger: &str) -> serde_json::Value {
    let trigger_line = format!("trigger = \"{trigger}\"");
    let arm_line = format!("arm_name = \"{name}\"");
    let run_dir = run_default_tolerant(
        &scratch(name),
        "run",
        &[
            ("trigger = \"timer\"", &trigger_line),
            ("arm_name = \"arm0\"", &arm_line),
        ],
        2,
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
