//! Issue 13's soak with the real binaries, shortened: `armloop soak --duration 20s --window
//! 5s` brings the arm up in service mode, loops its trajectory and writes a report whose
//! windows, samples, allocation counts and verdicts are checked; a fault that no host stall
//! caused (the plant killed) ends the soak with that fault reported and a non-zero exit, never
//! re-armed; and a stall of the plant (SIGSTOP for longer than the sensor-stale limit: to the
//! soak, as a host stall looks) is re-armed and the trajectory started again.

use armloop_tests::service::ArmUp;
use armloop_tests::{armloop, bin, binaries, read_json, scratch, serial, tolerant_of_host_stalls};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const ARM: &str = "arm0";

/// The default scenario, tolerant of this host's stalls: a stall must not latch a fault these
/// tests did not ask for; a killed plant is still seen at once. Beyond the shared edits, the
/// torque and speed limits are raised (5 N m, 12.57 rad/s → 50): on a busy host a 13 ms plant
/// stall made the law's torque and the speed estimate jump past them (`limit_exceeded`, which
/// the soak rightly does not take for a host stall below 20 ms).
fn scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.toml"),
    )
    .expect("default.toml");
    let mut text = tolerant_of_host_stalls(&text, false);
    for (from, to) in [
        ("dq_max = [12.57, 12.57]", "dq_max = [50.0, 50.0]"),
        ("tau_max = [5.0, 5.0]", "tau_max = [50.0, 50.0]"),
    ] {
        assert!(text.contains(from), "default.toml has no `{from}`");
        text = text.replacen(from, to, 1);
    }
    let path = dir.join("soak.toml");
    std::fs::write(&path, text).expect("write scenario");
    path
}

fn soak_command(out: &Path, sc: &Path, duration: &str) -> Command {
    let mut c = Command::new(bin("armloop"));
    c.args([
        "soak",
        "--duration",
        duration,
        "--window",
        "5s",
        "--sample",
        "1",
    ])
    .arg("--out")
    .arg(out)
    .arg("--scenario")
    .arg(sc)
    .env("ARMLOOP_BIN_DIR", binaries())
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    c
}

fn verdict(report: &serde_json::Value, name: &str) -> bool {
    report["verdicts"]
        .as_array()
        .expect("verdicts")
        .iter()
        .find(|v| v["name"] == name)
        .unwrap_or_else(|| panic!("no verdict `{name}`"))["pass"]
        .as_bool()
        .expect("pass")
}

/// The plant's pid once the soak's arm runs its trajectory (the soak's output if it never does).
fn running_plant(out: &Path, child: &mut Child, started: Instant) -> u32 {
    let pid_file = out.join("run/plant-emulator.pid");
    loop {
        if let Some(pid) = std::fs::read_to_string(&pid_file)
            .ok()
            .and_then(|p| p.trim().parse::<u32>().ok())
        {
            let status = armloop(&["ctl", ARM, "status"]);
            if String::from_utf8_lossy(&status.stdout).contains("[state running") {
                return pid;
            }
        }
        if started.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            let mut text = String::new();
            if let Some(mut e) = child.stderr.take() {
                let _ = e.read_to_string(&mut text);
            }
            panic!("the soak's arm never ran:\n{text}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn a_20_s_soak_reports_its_windows_samples_no_allocations_and_passes() {
    let _serial = serial();
    let dir = scratch("soak_20s");
    let out = dir.join("soak");
    let _cleanup = ArmUp::new(ARM, out.join("run"));
    let sc = scenario(&dir);
    let o = soak_command(&out, &sc, "20s")
        .output()
        .expect("armloop soak");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let r = read_json(&out.join("soak-report.json"));
    assert_eq!(o.status.code(), Some(0), "the soak failed:\n{text}");
    assert!(r["pass"].as_bool().expect("pass"), "{text}");
    // 20 s in 5 s windows: four, each with a controller's cycles and wake-ups in it.
    let windows = r["windows"].as_array().expect("windows");
    assert_eq!(windows.len(), 4, "{text}");
    for w in windows {
        assert!(w["cycles"].as_u64().expect("cycles") > 1_000, "{w}");
        let count = w["wakeup_us"]["count"].as_u64().expect("count");
        assert_eq!(
            count,
            w["telemetry_frames"].as_u64().expect("frames"),
            "{w}"
        );
        assert!(count > 1_000, "{w}");
        assert!(w["wakeup_us"]["p99"].as_f64().expect("p99") > 0.0, "{w}");
    }
    // Samples every second, each with both daemons' RSS, the shared memory and the disk.
    let samples = r["samples"].as_array().expect("samples");
    assert!(samples.len() >= 15, "{} samples", samples.len());
    for s in &samples[..samples.len() - 1] {
        assert!(s["controller_rss"].as_u64().expect("rss") > 1 << 20, "{s}");
        assert!(s["plant_rss"].as_u64().expect("rss") > 1 << 20, "{s}");
        assert!(s["shm_files"].as_u64().expect("files") > 0, "{s}");
    }
    assert!(samples.last().unwrap()["disk_bytes"].as_u64().unwrap() > 0);
    // The trajectory (about 7.3 s) was started again when it ended.
    assert!(r["starts"].as_u64().expect("starts") >= 2, "{text}");
    assert_eq!(r["daemons"]["controller_allocations_in_loop"], 0);
    assert_eq!(r["daemons"]["plant_allocations_in_loop"], 0);
    for name in [
        "controller RSS flat",
        "plant RSS flat",
        "disk bounded",
        "controller loop allocations 0",
        "plant loop allocations 0",
        "frames lost explained",
        "faults explained by host stalls",
        "ran its whole length",
    ] {
        assert!(verdict(&r, name), "{name}: {text}");
    }
    let md = std::fs::read_to_string(out.join("soak-report.md")).expect("soak-report.md");
    assert!(
        md.contains("## Windows (5 s)") && md.contains("**PASS**"),
        "{md}"
    );
}

#[test]
fn a_fault_no_host_stall_caused_ends_the_soak_and_is_reported_not_re_armed() {
    let _serial = serial();
    let dir = scratch("soak_fault");
    let out = dir.join("soak");
    let _cleanup = ArmUp::new(ARM, out.join("run"));
    let sc = scenario(&dir);
    // Built before the clock starts (bin() builds the binaries once per test process).
    let mut cmd = soak_command(&out, &sc, "60s");
    let started = Instant::now();
    let mut child = cmd.spawn().expect("armloop soak");
    // Once the arm runs its trajectory, kill the plant.
    let plant = running_plant(&out, &mut child, started);
    armloop_tests::kill(plant, libc::SIGKILL);
    // The soak ends on the fault, long before its 60 s.
    let o = loop {
        if let Some(_status) = child.try_wait().expect("wait") {
            break child.wait_with_output().expect("output");
        }
        assert!(
            started.elapsed() < Duration::from_secs(50),
            "the soak went on after the plant died"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(o.status.code(), Some(1), "{text}");
    let r = read_json(&out.join("soak-report.json"));
    let faults = r["faults"].as_array().expect("faults");
    assert_eq!(faults.len(), 1, "{text}");
    let f = &faults[0];
    assert_eq!(f["fault"], "sensor_stale", "{f}");
    assert!(
        f["reason"]
            .as_str()
            .unwrap()
            .contains("plant process exited"),
        "{f}"
    );
    assert!(f["host_stall"].is_null(), "judged a host stall: {f}");
    assert_eq!(f["rearmed"], false, "{f}");
    assert!(
        r["ended_early"]
            .as_str()
            .unwrap_or("")
            .contains("sensor_stale"),
        "{text}"
    );
    assert!(!verdict(&r, "faults explained by host stalls"));
    assert!(!r["pass"].as_bool().unwrap());
    let md = std::fs::read_to_string(out.join("soak-report.md")).expect("soak-report.md");
    assert!(
        md.contains("`sensor_stale`") && md.contains("the soak ended on it"),
        "{md}"
    );
}

#[test]
fn a_stall_of_the_plant_past_the_sensor_stale_limit_is_re_armed_and_the_soak_goes_on() {
    let _serial = serial();
    let dir = scratch("soak_stall");
    let out = dir.join("soak");
    let _cleanup = ArmUp::new(ARM, out.join("run"));
    let sc = scenario(&dir);
    // Built before the clock starts (bin() builds the binaries once per test process).
    let mut cmd = soak_command(&out, &sc, "25s");
    let started = Instant::now();
    let mut child = cmd.spawn().expect("armloop soak");
    let plant = running_plant(&out, &mut child, started);
    // 1.5 s stopped: past the scenario's 1 s sensor_stale limit, as a long host stall would.
    armloop_tests::kill(plant, libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(1_500));
    armloop_tests::kill(plant, libc::SIGCONT);
    let o = child.wait_with_output().expect("output");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let r = read_json(&out.join("soak-report.json"));
    let faults = r["faults"].as_array().expect("faults");
    assert!(!faults.is_empty(), "no fault latched: {text}");
    let f = &faults[0];
    assert_eq!(f["fault"], "sensor_stale", "{f}");
    assert!(
        f["host_stall"]
            .as_str()
            .unwrap_or("")
            .contains("plant tick max"),
        "not judged a host stall: {f}"
    );
    assert_eq!(f["rearmed"], true, "{f}");
    assert!(r["ended_early"].is_null(), "{text}");
    assert!(verdict(&r, "faults explained by host stalls"), "{text}");
    // Started again after the re-arm.
    let t_fault = f["t_s"].as_f64().expect("t_s");
    let restarts = r["events"]
        .as_array()
        .expect("events")
        .iter()
        .filter(|e| e["kind"] == "start" && e["t_s"].as_f64().unwrap_or(0.0) > t_fault)
        .count();
    assert!(restarts >= 1, "no start after the re-arm: {text}");
    // The commands the stopped plant never read are lost frames, each explained by its stall.
    assert!(verdict(&r, "frames lost explained"), "{text}");
}
