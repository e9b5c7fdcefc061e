//! Finding 6 with the real daemons: a stop a controller asked for (the braking commands it
//! sends as its run ends) latches at the plant. The next controller without `--rearm` cannot
//! move the arm and sees the plant's latched brake (exit 3); one that re-arms runs.

use armloop_tests::*;
use std::process::Command;

#[test]
fn f06_a_stop_the_controller_asked_for_holds_until_the_next_controller_rearms() {
    let _s = serial();
    let dir = scratch("f06-stop-latches");
    let scenario = default_scenario_with_arm(&dir, "f06-stop");
    let text = std::fs::read_to_string(&scenario).unwrap();
    let text =
        tolerant_of_host_stalls(&text, false).replacen("[timing]", "[timing]\nduration_s = 0.8", 1);
    std::fs::write(&scenario, text).unwrap();
    let sc = scenario.to_str().unwrap();
    let plant_dir = dir.join("plant");
    std::fs::create_dir_all(&plant_dir).unwrap();
    let mut plant = plant_daemon(sc, plant_dir.to_str().unwrap(), &[]);
    let run = |extra: &[&str], out: &std::path::Path| {
        std::fs::create_dir_all(out).unwrap();
        Command::new(bin("controller"))
            .args(["--scenario", sc, "--out", out.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap()
    };
    // Controller 1 completes its run within the trajectory's 1 s hold at the start point (so
    // that the arm is where the next controller begins) and asks for the stop as it ends.
    let first = run(&[], &dir.join("first"));
    assert_eq!(
        first.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    // Controller 2 does not re-arm: the plant stays braked and the controller says so.
    let second = run(&[], &dir.join("second"));
    assert_eq!(
        second.status.code(),
        Some(3),
        "a plain ENABLE released the stop the first controller asked for: {}",
        String::from_utf8_lossy(&second.stderr)
    );
    let c2 = read_json(&dir.join("second/controller-report.json"));
    let kinds: Vec<String> = events(&c2, "safety.events")
        .into_iter()
        .map(|e| e.1)
        .collect();
    assert_eq!(
        kinds.first().map(String::as_str),
        Some("plant_braked"),
        "{kinds:?}"
    );
    // Controller 3 re-arms and completes.
    let third = run(&["--rearm"], &dir.join("third"));
    assert_eq!(
        third.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&third.stderr)
    );
    plant.stop();
    let p = read_json(&plant_dir.join("plant-report.json"));
    let pev: Vec<String> = events(&p, "driver.events")
        .into_iter()
        .map(|e| e.1)
        .collect();
    assert_eq!(pev.iter().filter(|k| *k == "rearmed").count(), 1, "{pev:?}");
    assert_eq!(num(&p, "plant.moved_while_braked_rad"), 0.0);
}
