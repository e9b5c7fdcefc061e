//! Issue 13's many arms with the real binaries: two arms up at once on one host (`armloop up`
//! twice, the second with `--arm` over the same scenario file), both tracking; killing arm A's
//! plant brakes arm A (its controller latches `sensor_stale`, "the plant process exited", in
//! its status and its events) while arm B keeps running with no fault and no event of A's on
//! B's channel; `armloop status` lists both with their states; `armloop up` of A again
//! (which cleans A's dead plant node) leaves B alone; `armloop down` of each. Timing is not
//! judged here (the bench's figures do that: README "Many arms").

use armloop_tests::service::{
    ctl, output_text as text, state, wait_state, ArmObserver, ArmUp, STATE_TIMEOUT,
};
use armloop_tests::{armloop, read_json, scratch, serial, tolerant_of_host_stalls};
use ipc_types::sensor_status;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const A: &str = "arma";
const B: &str = "armb";

/// The default scenario, tolerant of this host's stalls (a stall must not latch a fault the
/// test did not ask for; a plant's death is still seen at once), on arm `arma`.
fn scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.toml"),
    )
    .expect("default.toml");
    let text = tolerant_of_host_stalls(&text, false).replacen(
        "arm_name = \"arm0\"",
        &format!("arm_name = \"{A}\""),
        1,
    );
    assert!(text.contains("arm_name = \"arma\""));
    let path = dir.join("arms.toml");
    std::fs::write(&path, text).expect("write scenario");
    path
}

fn pid(dir: &Path, name: &str) -> u32 {
    std::fs::read_to_string(dir.join(format!("{name}.pid")))
        .expect("pid file")
        .trim()
        .parse()
        .expect("a pid")
}

/// The lines `armloop status` prints for `arm`: its process line and its state line.
fn status_of(listing: &str, arm: &str) -> String {
    let mut lines = listing.lines();
    while let Some(l) = lines.next() {
        if l.starts_with(&format!("{arm}: ")) {
            return format!("{l}\n{}", lines.next().unwrap_or(""));
        }
    }
    panic!("armloop status does not list {arm}: {listing}");
}

fn up(sc: &Path, run: &Path, arm: Option<&str>) -> std::process::Output {
    let mut args = vec![
        "up",
        "--scenario",
        sc.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ];
    if let Some(a) = arm {
        args.extend(["--arm", a]);
    }
    armloop(&args)
}

/// Fault names an event of B must not carry (rt::Fault's names).
const FAULTS: [&str; 9] = [
    "sensor_stale",
    "invalid_frame",
    "sequence_gap",
    "plant_braked",
    "operator_stop",
    "deadline_fault",
    "limit_exceeded",
    "reference_unreachable",
    "singular_pose",
];

#[test]
fn two_arms_on_one_host_and_a_plant_killed_in_one_brakes_only_that_arm() {
    let _serial = serial();
    let dir = scratch("many_arms");
    let (run_a, run_b) = (dir.join("run-a"), dir.join("run-b"));
    let sc = scenario(&dir);
    let out = up(&sc, &run_a, None);
    let _ups = [ArmUp::new(A, run_a.clone()), ArmUp::new(B, run_b.clone())];
    assert!(out.status.success(), "up {A}: {}", text(&out));
    // The same scenario file for the second arm, its name from --arm.
    let out = up(&sc, &run_b, Some(B));
    assert!(out.status.success(), "up {B}: {}", text(&out));
    assert!(text(&out).starts_with("armb up:"), "{}", text(&out));
    let written = std::fs::read_to_string(run_b.join("scenario.toml")).unwrap();
    assert!(written.contains("arm_name = \"armb\""), "{written}");
    // A bad --arm is refused before anything starts.
    let bad = up(&sc, &dir.join("run-bad"), Some("Arm B"));
    assert!(!bad.status.success());
    assert!(text(&bad).contains("not allowed"), "{}", text(&bad));

    let mut obs_a = ArmObserver::open(A);
    let mut obs_b = ArmObserver::open(B);
    for arm in [A, B] {
        let (code, line) = ctl(arm, &["start", "default"]);
        assert_eq!(code, 0, "start {arm}: {line}");
    }
    wait_state(A, "running");
    wait_state(B, "running");
    for o in [&mut obs_a, &mut obs_b] {
        assert_eq!(
            o.now().status & sensor_status::BRAKED,
            0,
            "a drive is braked"
        );
    }
    let listing = text(&armloop(&["status"]));
    assert!(
        status_of(&listing, A).contains("state running"),
        "{listing}"
    );
    assert!(
        status_of(&listing, B).contains("state running"),
        "{listing}"
    );

    // Kill A's plant.
    let plant_a = pid(&run_a, "plant-emulator");
    let plant_b = pid(&run_b, "plant-emulator");
    assert_ne!(plant_a, plant_b);
    armloop_tests::kill(plant_a, libc::SIGKILL);
    let (_, fault) = wait_state(A, "faulted");
    assert_eq!(fault, "sensor_stale", "A's fault");
    let deadline = Instant::now() + STATE_TIMEOUT;
    while !obs_a
        .events()
        .iter()
        .any(|(s, k, r)| s == "controller" && k == "sensor_stale" && r.contains("plant process"))
    {
        assert!(
            Instant::now() < deadline,
            "no sensor_stale event of A's plant death: {:?}",
            obs_a.events()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(obs_a
        .events()
        .iter()
        .any(|(_, k, r)| k == "state" && r.contains("-> faulted (sensor_stale)")));

    // B: still tracking, no fault, its drive energized, nothing of A's on its channel.
    std::thread::sleep(Duration::from_millis(500));
    let (sb, fb) = state(B);
    assert!(
        ["running", "holding"].contains(&sb.as_str()) && fb.is_empty(),
        "B changed: state {sb}, fault {fb}"
    );
    assert_eq!(obs_b.now().status & sensor_status::BRAKED, 0, "B braked");
    let listing = text(&armloop(&["status"]));
    let a_lines = status_of(&listing, A);
    assert!(
        a_lines.contains("state faulted (sensor_stale)"),
        "{listing}"
    );
    assert!(a_lines.contains("plant dead"), "{listing}");
    assert!(!a_lines.contains("plant-emulator pid"), "{listing}");
    let b_lines = status_of(&listing, B);
    assert!(b_lines.contains("plant-emulator pid"), "{listing}");
    assert!(b_lines.contains("plant alive"), "{listing}");

    // A down (its controller; the plant is gone), then up again: the dead node is cleaned,
    // B's live ones are not touched.
    let down_a = armloop(&["down", A]);
    assert!(down_a.status.success(), "down {A}: {}", text(&down_a));
    let report_a = read_json(&run_a.join("controller-report.json"));
    assert_eq!(report_a["safety"]["fault"].as_str(), Some("sensor_stale"));
    let run_a2 = dir.join("run-a2");
    let again = up(&sc, &run_a2, None);
    assert!(again.status.success(), "up {A} again: {}", text(&again));
    let _ups2 = ArmUp::new(A, run_a2.clone());
    assert_eq!(state(A).0, "braked");
    let (sb, fb) = state(B);
    assert!(
        ["running", "holding"].contains(&sb.as_str()) && fb.is_empty(),
        "B changed when A came up again: state {sb}, fault {fb}"
    );

    let b_events: Vec<_> = obs_b.events().to_vec();
    assert!(
        b_events.iter().any(|(_, k, _)| k == "start"),
        "B's events lack its own start: {b_events:?}"
    );
    for (s, k, r) in &b_events {
        assert!(
            !FAULTS.contains(&k.as_str()),
            "B saw a fault event {s}/{k}: {r}"
        );
        assert!(
            !r.contains("faulted") && !r.contains("stopping") && !r.contains(A),
            "B's events carry {s}/{k}: {r}"
        );
    }

    // Each down: B's controller first, then its plant.
    for (arm, run) in [(A, &run_a2), (B, &run_b)] {
        let d = armloop(&["down", arm]);
        let t = text(&d);
        assert!(d.status.success(), "down {arm}: {t}");
        assert!(
            t.find("controller").unwrap() < t.find("plant-emulator").unwrap(),
            "{t}"
        );
        let report = read_json(&run.join("controller-report.json"));
        assert_eq!(report["rt"]["allocations_in_loop"].as_u64(), Some(0));
    }
    let report_b = read_json(&run_b.join("controller-report.json"));
    assert!(
        report_b["safety"]["fault"].is_null(),
        "B latched a fault: {}",
        report_b["safety"]
    );
    let listing = text(&armloop(&["status"]));
    assert!(listing.contains("no arm is up"), "{listing}");
}
