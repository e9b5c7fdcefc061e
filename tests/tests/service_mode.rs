//! Issue 13's service mode with the real binaries: `armloop up` starts the plant and a
//! service-mode controller detached, `armloop ctl` drives the arm through start → hold →
//! start → stop → rearm → start, each state checked from the plant's own truth (the drive
//! state bits of its sensor frames) and from the events on `hil/<arm>/events`; bad requests
//! are refused with a reason and change nothing; `armloop down` stops the controller first,
//! and the controller's loop allocated nothing though it took every change.

use armloop_tests::service::{self, ArmObserver, ArmUp, STATE_TIMEOUT};
use armloop_tests::{armloop, read_json, scratch, serial, tolerant_of_host_stalls};
use ipc_types::sensor_status;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const ARM: &str = "arm0";

fn ctl(args: &[&str]) -> (i32, String) {
    service::ctl(ARM, args)
}

/// The state the controller reports (`[state X...]` of `ctl status`).
fn state() -> String {
    service::state(ARM).0
}

fn wait_state(want: &str) {
    service::wait_state(ARM, want);
}

fn braked(bits: u32) -> bool {
    bits & sensor_status::BRAKED != 0
}

/// The default scenario, tolerant of this host's stalls (a stall must not latch a fault the
/// test did not ask for), joint 1 limited to [-1.0, 0.4] rad (the default ellipse needs
/// [-0.80, 0.24]), into `dir`.
fn scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.toml"),
    )
    .expect("default.toml");
    let text = tolerant_of_host_stalls(&text, false)
        .replacen("q_min = [-3.1416, 0.0]", "q_min = [-1.0, 0.0]", 1)
        .replacen("q_max = [3.1416, 3.1416]", "q_max = [0.4, 3.1416]", 1);
    let path = dir.join("service.toml");
    std::fs::write(&path, text).expect("write scenario");
    path
}

/// A trajectory file: the default ellipse moved to (0.12, 0.12) m, whose joint 1 reaches
/// about 0.54 rad, beyond the daemon's 0.4 rad limit.
fn outside_limits(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.toml"),
    )
    .expect("default.toml");
    let text = text.replacen("center = [0.18, 0.06]", "center = [0.12, 0.12]", 1);
    assert!(text.contains("center = [0.12, 0.12]"));
    let path = dir.join("outside.toml");
    std::fs::write(&path, text).expect("write trajectory");
    path
}

#[test]
fn service_mode_start_hold_start_stop_rearm_start_and_bad_requests_change_nothing() {
    let _serial = serial();
    let dir = scratch("service_mode");
    let run = dir.join("run");
    let sc = scenario(&dir);
    let out = armloop(&[
        "up",
        "--scenario",
        sc.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    let _up = ArmUp::new(ARM, run.clone());
    assert!(
        out.status.success(),
        "armloop up failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "controller.pid",
        "plant-emulator.pid",
        "controller.log",
        "scenario.toml",
    ] {
        assert!(run.join(f).is_file(), "{f} missing from the run folder");
    }
    // A second `up` of the same arm is refused and disturbs nothing.
    let again = armloop(&["up", "--scenario", sc.to_str().unwrap()]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("already in use"));

    // `armloop status` lists the arm, its processes and its state.
    let listed = armloop(&["status"]);
    let text = String::from_utf8_lossy(&listed.stdout);
    assert!(listed.status.success(), "{text}");
    for want in [
        "arm0: ",
        "controller pid",
        "plant-emulator pid",
        "state braked",
        "uptime",
    ] {
        assert!(text.contains(want), "armloop status lacks `{want}`: {text}");
    }

    let mut plant = ArmObserver::open(ARM);
    // The safe start: braked and idle; the drive waits for its first ENABLE, not latched.
    assert_eq!(state(), "braked");
    let f = plant.now();
    assert!(braked(f.status) && f.has(sensor_status::WAITING_FOR_COMMAND));

    // start → the drive runs; the approach, then the trajectory.
    let (code, text) = ctl(&["start", "default"]);
    assert_eq!(code, 0, "{text}");
    wait_state("running");
    plant.wait_drive("running", |b| !braked(b));

    // A re-arm while running is refused and changes nothing.
    let (code, text) = ctl(&["rearm"]);
    assert_eq!(code, 1, "rearm while running must be refused: {text}");
    assert!(text.contains("nothing is latched"), "{text}");
    assert_eq!(state(), "running");
    assert!(!braked(plant.now().status));

    // hold → holds where it is, energized.
    let (code, text) = ctl(&["hold"]);
    assert_eq!(code, 0, "{text}");
    wait_state("holding");
    let a = plant.now();
    std::thread::sleep(Duration::from_millis(300));
    let b = plant.now();
    assert!(!braked(b.status), "hold must not brake the drive");
    for i in 0..2 {
        assert!(
            (a.q[i] - b.q[i]).abs() < 0.02,
            "joint {i} moved while holding"
        );
    }

    // Bad requests while holding: each refused with its reason, nothing changes.
    let malformed = dir.join("malformed.toml");
    std::fs::write(&malformed, "this is = = not toml\n").unwrap();
    let outside = outside_limits(&dir);
    for (args, why) in [
        (vec!["start", "no-such-trajectory"], "UnknownSource"),
        (vec!["start", malformed.to_str().unwrap()], "Invalid"),
        (vec!["start", outside.to_str().unwrap()], "OutsideLimits"),
        (
            vec!["start", "default", "--law", "no-such-law"],
            "UnknownSource",
        ),
        (vec!["launch"], "not a request"),
    ] {
        let (code, text) = ctl(&args);
        assert_ne!(code, 0, "{args:?} must be refused: {text}");
        assert!(text.contains(why), "{args:?}: expected {why}: {text}");
        assert_eq!(state(), "holding", "{args:?} changed the state");
        assert!(!braked(plant.now().status), "{args:?} braked the drive");
    }
    let held = plant.now();
    for i in 0..2 {
        assert!(
            (held.q[i] - b.q[i]).abs() < 0.02,
            "a refused request moved joint {i}"
        );
    }

    // start again from the hold.
    let (code, text) = ctl(&["start", "default"]);
    assert_eq!(code, 0, "{text}");
    wait_state("running");

    // stop → the controlled stop, then the plant's latched brake.
    let (code, text) = ctl(&["stop"]);
    assert_eq!(code, 0, "{text}");
    wait_state("faulted");
    plant.wait_drive("braked on a stop request", |b| {
        braked(b) && b & sensor_status::STOP_REQUESTED != 0
    });
    let (code, text) = ctl(&["start", "default"]);
    assert_eq!(code, 1, "start while faulted must be refused: {text}");
    assert!(text.contains("rearm first"), "{text}");
    assert!(braked(plant.now().status));

    // rearm → the plant's brake released, holding.
    let (code, text) = ctl(&["rearm"]);
    assert_eq!(code, 0, "{text}");
    wait_state("holding");
    plant.wait_drive("running again after the re-arm", |b| !braked(b));

    // start once more.
    let (code, text) = ctl(&["start", "default"]);
    assert_eq!(code, 0, "{text}");
    wait_state("running");
    assert!(!braked(plant.now().status));

    // The events tell the same story.
    let deadline = Instant::now() + STATE_TIMEOUT;
    let expected = [
        ("operator", "start", ""),
        ("controller", "state", "-> running"),
        ("operator", "refused", "nothing is latched"),
        ("operator", "hold", ""),
        ("controller", "state", "-> holding"),
        ("operator", "refused", "OutsideLimits"),
        ("operator", "stop", ""),
        ("controller", "operator_stop", ""),
        ("controller", "state", "-> faulted (operator_stop)"),
        ("controller", "plant_braked", ""),
        ("operator", "rearm", "operator_stop"),
    ];
    for (source, kind, reason) in expected {
        while !plant.saw(source, kind, reason) {
            assert!(
                Instant::now() < deadline,
                "no event {source}/{kind} with `{reason}`; saw {:?}",
                plant.events()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    // down: the controller first (it brakes the arm), then the plant.
    let down = armloop(&["down", ARM]);
    let text = String::from_utf8_lossy(&down.stdout);
    assert!(down.status.success(), "down failed: {text}");
    assert!(
        text.find("controller").unwrap() < text.find("plant-emulator").unwrap(),
        "{text}"
    );
    let report = read_json(&run.join("controller-report.json"));
    assert_eq!(
        report["rt"]["allocations_in_loop"].as_u64(),
        Some(0),
        "the loop allocated while taking the changes"
    );
    assert!(run.join("plant-report.json").is_file());
}
