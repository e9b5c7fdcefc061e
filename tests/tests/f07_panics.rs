//! Finding 7 with the real daemons: a panic in either one (the controller's real-time loop or
//! another of its threads; the plant's physics or another of its threads) ends in a safe stop
//! that the other side sees, and the panicking daemon exits with its own code (4) naming the
//! panic. The panics are injected by hidden flags that only the emulator setting allows.
//!
//! A panic on the plant's loop thread is also covered below the binary by
//! `hw-driver/tests/driver_core.rs::a_panic_inside_the_tick_still_safe_stops_and_deactivates_the_hardware`
//! (the driver core's `Drop` safe-stops on unwinding).

use armloop_tests::*;
use std::process::Command;

/// The exit code of a daemon that caught a panic and stopped safely.
const PANICKED: i32 = 4;

/// The host-tolerant default scenario on arm `arm`, 10 s long, in a fresh folder; (scenario,
/// run folder).
fn setup(name: &str, arm: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = scratch(name);
    let scenario = default_scenario_with_arm(&dir, arm);
    let text = tolerant_of_host_stalls(&std::fs::read_to_string(&scenario).unwrap(), false)
        .replacen("[timing]", "[timing]\nduration_s = 10", 1);
    std::fs::write(&scenario, text).unwrap();
    let run_dir = dir.join("run");
    std::fs::create_dir_all(&run_dir).unwrap();
    (scenario, run_dir)
}

/// The CLOCK_MONOTONIC time a daemon printed for its panic (`... panicked ... at <ns> ns`).
fn panic_ns(stderr: &str) -> Option<u64> {
    let line = stderr.lines().find(|l| l.contains("panicked"))?;
    let at = line.split(" at ").nth(1)?;
    at.split(" ns").next()?.trim().parse().ok()
}

#[test]
fn f07_a_controller_panic_brakes_the_plant_within_its_timeout_and_exits_naming_the_panic() {
    let _s = serial();
    for site in ["loop", "thread"] {
        let (scenario, run_dir) = setup(&format!("f07_ctl_{site}"), "f07-ctl");
        let (sc, rd) = (scenario.to_str().unwrap(), run_dir.to_str().unwrap());
        let mut plant = plant_daemon(sc, rd, &[]);
        let ctl = Command::new(bin("controller"))
            .args(["--scenario", sc, "--out", rd])
            .args(["--inject-panic-after", "1500", "--inject-panic-in", site])
            .output()
            .unwrap();
        let ctl_gone_ns = monotonic_ns();
        plant.stop();
        let stderr = String::from_utf8_lossy(&ctl.stderr);
        assert_eq!(
            ctl.status.code(),
            Some(PANICKED),
            "{site}: the controller must exit with its panic code:\n{stderr}"
        );
        assert!(
            stderr.contains("injected panic"),
            "{site}: stderr does not name the panic:\n{stderr}"
        );
        let at = panic_ns(&stderr)
            .unwrap_or_else(|| panic!("{site}: no panic time on stderr:\n{stderr}"));
        let p = read_json(&run_dir.join("plant-report.json"));
        assert!(
            num(&p, "driver.braked_ticks") > 0.0,
            "{site}: the plant did not brake"
        );
        // The plant brakes on the controller's BRAKE commands after the panic, and at the
        // latest when the controller's process ends (pidfd; an already braked drive latches
        // that silently): the controller was gone within the plant's command timeout.
        let timeout_ms = num(&p, "driver.command_timeout_ns") / 1e6;
        let gone_ms = (ctl_gone_ns as f64 - at as f64) / 1e6;
        assert!(
            gone_ms <= timeout_ms,
            "{site}: the controller ended {gone_ms:.3} ms after its panic (plant timeout {timeout_ms} ms)"
        );
        // Had the drive still been running, it reports the stop, also within the timeout.
        let ev = events(&p, "driver.events");
        if let Some(stale) = ev.iter().find(|e| e.1 == "command_stale") {
            let after_ms = (stale.0 as f64 - at as f64) / 1e6;
            assert!(
                (0.0..=timeout_ms).contains(&after_ms),
                "{site}: the plant latched {after_ms:.3} ms after the panic (timeout {timeout_ms} ms)"
            );
        }
    }
}

#[test]
fn f07_a_plant_panic_in_its_physics_or_another_thread_safe_stops_and_the_controller_brakes() {
    let _s = serial();
    for site in ["physics", "thread"] {
        let (scenario, run_dir) = setup(&format!("f07_plant_{site}"), "f07-plant");
        let (sc, rd) = (scenario.to_str().unwrap(), run_dir.to_str().unwrap());
        let plant_log = run_dir.join("plant.stderr");
        let mut plant = Daemon(
            Command::new(bin("plant-emulator"))
                .args(["run", "--scenario", sc, "--out", rd])
                .args(["--inject-panic-after", "1500", "--inject-panic-in", site])
                .stderr(std::fs::File::create(&plant_log).unwrap())
                .spawn()
                .unwrap(),
        );
        let ctl = Command::new(bin("controller"))
            .args(["--scenario", sc, "--out", rd])
            .output()
            .unwrap();
        // The controller has ended; the plant must have ended on its own before (its panic).
        let plant_code = match plant.0.try_wait() {
            Ok(Some(st)) => st.code(),
            _ => {
                plant.stop();
                panic!("{site}: the plant still runs after its panic and the controller's end");
            }
        };
        let pstderr = std::fs::read_to_string(&plant_log).unwrap_or_default();
        assert_eq!(
            plant_code,
            Some(PANICKED),
            "{site}: the plant must exit with its panic code:\n{pstderr}"
        );
        assert!(
            pstderr.contains("injected panic") && pstderr.contains("safe-stopped"),
            "{site}: the plant's stderr does not name the panic and the safe stop:\n{pstderr}"
        );
        let cstderr = String::from_utf8_lossy(&ctl.stderr);
        assert_eq!(
            ctl.status.code(),
            Some(3),
            "{site}: the controller must end on a latched fault:\n{cstderr}"
        );
        let c = read_json(&run_dir.join("controller-report.json"));
        let ev = events(&c, "safety.events");
        assert!(
            ev.iter()
                .any(|e| e.1 == "sensor_stale" && e.2.contains("plant")),
            "{site}: the controller did not latch on the plant's end: {ev:?}"
        );
        // The controller's last commands were brakes (bit 0 = ENABLE cleared).
        let csv = std::fs::read_to_string(run_dir.join("telemetry.csv")).unwrap();
        let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
        assert_eq!(
            last[20].parse::<u32>().unwrap() & 1,
            0,
            "{site}: still enabled after the plant's death"
        );
    }
}
