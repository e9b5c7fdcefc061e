//! What the fault-injection tests share: the tolerant scenario, starting `armloop run` or a
//! plant/controller pair, finishing a run, counting its telemetry rows. Each test file uses a
//! part of it.
#![allow(dead_code)]

use armloop_tests::*;
use std::process::{Child, Command, Stdio};

pub const SIGKILL: i32 = 9;
pub const SIGSTOP: i32 = 19;
pub const SIGCONT: i32 = 18;

/// The default scenario on its own `arm`, in `dir`, made [`tolerant_of_host_stalls`].
pub fn fault_scenario(
    dir: &std::path::Path,
    arm: &str,
    keep_command_timeout: bool,
) -> std::path::PathBuf {
    let scenario = default_scenario_with_arm(dir, arm);
    let text = std::fs::read_to_string(&scenario).unwrap();
    std::fs::write(
        &scenario,
        tolerant_of_host_stalls(&text, keep_command_timeout),
    )
    .unwrap();
    scenario
}

/// `armloop run` of the host-tolerant default scenario on its own arm, for `seconds`, in the
/// background.
pub fn start_run(name: &str, arm: &str, seconds: &str) -> (Child, std::path::PathBuf) {
    start_run_with(name, arm, seconds, false)
}

/// [`start_run`], keeping the default command timeout if `keep_command_timeout`.
pub fn start_run_with(
    name: &str,
    arm: &str,
    seconds: &str,
    keep_command_timeout: bool,
) -> (Child, std::path::PathBuf) {
    let dir = scratch(name);
    let scenario = fault_scenario(&dir, arm, keep_command_timeout);
    let run_dir = dir.join("run");
    let child = Command::new(bin("armloop"))
        .args([
            "run",
            "--scenario",
            scenario.to_str().unwrap(),
            "--duration",
            seconds,
        ])
        .args(["--out", run_dir.to_str().unwrap()])
        .env("ARMLOOP_BIN_DIR", binaries())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start armloop");
    (child, run_dir)
}

pub fn finish(child: Child) -> (Option<i32>, String) {
    let out = child.wait_with_output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text)
}

/// Rows of a run folder's telemetry.csv (without the header).
pub fn telemetry_rows(run_dir: &std::path::Path) -> u64 {
    std::fs::read_to_string(run_dir.join("telemetry.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .count() as u64
}

/// Starts plant-emulator and controller directly (extra args for fault injection) on a
/// scenario written from the default with `edit` applied; waits for both; returns
/// (controller exit code, run folder).
pub fn run_pair(
    name: &str,
    arm: &str,
    edit: &dyn Fn(String) -> String,
    plant_extra: &[&str],
    ctl_extra: &[&str],
) -> (Option<i32>, std::path::PathBuf) {
    let dir = scratch(name);
    let scenario = fault_scenario(&dir, arm, false);
    let text = edit(std::fs::read_to_string(&scenario).unwrap());
    std::fs::write(&scenario, text + "\n").unwrap();
    let run_dir = dir.join("run");
    std::fs::create_dir_all(&run_dir).unwrap();
    let sc = scenario.to_str().unwrap();
    let rd = run_dir.to_str().unwrap();
    let mut plant = plant_daemon(sc, rd, plant_extra);
    let ctl = Command::new(bin("controller"))
        .args(["--scenario", sc, "--out", rd])
        .args(ctl_extra)
        .output()
        .unwrap();
    plant.stop();
    (ctl.status.code(), run_dir)
}

/// A scenario edit: the run lasts `seconds`.
pub fn with_duration(seconds: &str) -> impl Fn(String) -> String + '_ {
    move |t: String| t.replacen("[timing]", &format!("[timing]\nduration_s = {seconds}"), 1)
}
