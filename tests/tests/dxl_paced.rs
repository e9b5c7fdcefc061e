//! The paced emulated bus end to end: `armloop run --emulate-bus --pace-bus` on the 500 Hz,
//! 1 Mbps XM430 scenario completes (controller, `hw-driver`, `plant-emulator dxl-bus --pace`),
//! its bus round trip carries the wire time of 1 Mbps, no servo refused its Torque Enable,
//! and every emulated servo ends with torque off.
//!
//! The shipped scenario is edited only so that this VM's host stalls do not end the run
//! (`xm430_tolerant_of_host_stalls`) and its law softened to w_n = 50 rad/s (`softer_gains`):
//! the shipped w_n = 100 rad/s is stable at the paced bus's loop delay on a quiet host (a
//! period plus the 0.7 ms read, 2.7 ms), not at the delays of a busy shared VM. With
//! `tools/measure/inject-stalls.py 60 40` beside it (3-40 ms stops of a daemon every
//! 100-300 ms), 8 of 8 runs passed at w_n = 50 and 0 of 8 at w_n = 100.

use armloop_tests::*;
use std::path::Path;

fn run(scenario: &Path, out: &Path) -> std::process::Output {
    std::process::Command::new(bin("armloop"))
        .args(["run", "--scenario", scenario.to_str().unwrap()])
        .args(["--emulate-bus", "--pace-bus", "--duration", "3"])
        .args(["--out", out.to_str().unwrap()])
        .env("ARMLOOP_BIN_DIR", binaries())
        .output()
        .expect("start armloop")
}

#[test]
fn a_paced_run_at_1_mbps_and_500_hz_completes() {
    let _s = serial();
    let dir = scratch("dxl_paced_500hz");
    let shipped =
        std::fs::read_to_string(workspace_root().join("scenarios/xm430-ellipse-500hz.toml"))
            .unwrap();
    assert!(shipped.contains("baud = 1000000") && shipped.contains("period_us = 2000"));
    let scenario = dir.join("paced.toml");
    std::fs::write(
        &scenario,
        softer_gains(&xm430_tolerant_of_host_stalls(&shipped)),
    )
    .unwrap();
    let out_dir = dir.join("run");
    let out = run(&scenario, &out_dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "paced run failed:\n{stderr}\n{stdout}"
    );
    let summary = read_json(&out_dir.join("summary.json"));
    assert_eq!(summary["end_reason"], "completed", "{stdout}");

    let truth = read_json(&out_dir.join("bus-truth.json"));
    assert_eq!(truth["paced"], true, "the bus was not paced");
    assert_eq!(truth["baud"], 1_000_000);
    for s in truth["servos"].as_array().expect("servos") {
        assert_eq!(s["torque_enabled"], false, "torque left on: {s}");
    }

    let report = read_json(&out_dir.join("hw-driver-report.json"));
    let bus = &report["bus"];
    assert!(bus["fault"].is_null(), "bus fault: {}", bus["fault"]);
    assert!(
        num(bus, "rearms") >= 1.0,
        "the torque was never enabled: {bus}"
    );
    // The driver's round trip is measured from before the request: at 1 Mbps a 16-byte
    // SYNC READ and two 24-byte replies are 640 µs on the wire, which the emulator never
    // shortens (how much later this host delivers them is not asserted).
    let p50 = num(bus, "round_trip_us.p50");
    assert!(
        p50 >= 600.0,
        "bus round trip p50 {p50} µs: shorter than 1 Mbps carries the bytes"
    );
}

/// The shipped law at w_n = 50 rad/s instead of 100 (critically damped both), for a shared
/// host's loop delay. The paced bus's delay is a period plus the read, 2.7 ms; on a busy CI VM
/// the round trip reached 7.9 ms at p99 (CI, stop 19: w_n = 100 oscillated into the fence at
/// 8 rad/s). A PD's crossover is about 2.2 w_n: at w_n = 100, 8 ms of delay costs 100 degrees
/// of phase, more than the loop has; at w_n = 50, 50 degrees, which it has.
fn softer_gains(text: &str) -> String {
    let (from, to) = ("kp = 10000.0\nkd = 200.0", "kp = 2500.0\nkd = 100.0");
    assert!(text.contains(from), "the XM430 scenario's gains changed");
    text.replacen(from, to, 1)
}
