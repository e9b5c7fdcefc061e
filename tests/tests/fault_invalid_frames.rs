//! Fault injection with the real daemons: invalid sensor frames and invalid commands are
//! rejected, counted, and latch a safe stop on the side that receives them.

use armloop_tests::*;
use fault_rig::*;

mod fault_rig;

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
