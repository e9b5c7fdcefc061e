//! Finding 11 with the real launcher (`armloop run`): a Ctrl-C at a terminal (SIGINT to the
//! launcher's whole process group) reaches only the launcher, which stops the controller
//! first and the plant once the controller is gone; a launcher killed with SIGKILL takes both
//! daemons down with it (parent-death signal), the plant braking on its way out.

use armloop_tests::*;
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Kills (SIGKILL) every pid it holds when dropped, so that a failing test leaves no daemon
/// behind that outlived its launcher.
struct Reaper(Vec<u32>);

impl Drop for Reaper {
    fn drop(&mut self) {
        for &pid in &self.0 {
            if alive(pid) {
                kill(pid, libc::SIGKILL);
            }
        }
    }
}

/// True while `pid` exists and is not a zombie.
fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => stat
            .rfind(')')
            .and_then(|i| stat[i + 2..].split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X"),
        Err(_) => false,
    }
}

fn pgid(pid: u32) -> i32 {
    // SAFETY: getpgid(2) only reads another process's process group id.
    unsafe { libc::getpgid(pid as libc::pid_t) }
}

/// `armloop run` of the host-tolerant default scenario on arm `arm` for `seconds`, started in
/// a process group of its own (as a shell starts a foreground job).
fn start_launcher(name: &str, arm: &str, seconds: &str) -> (Child, PathBuf) {
    let dir = scratch(name);
    let scenario = default_scenario_with_arm(&dir, arm);
    let text = std::fs::read_to_string(&scenario).unwrap();
    std::fs::write(&scenario, tolerant_of_host_stalls(&text, false)).unwrap();
    let run_dir = dir.join("run");
    let child = Command::new(bin("armloop"))
        .args(["run", "--scenario", scenario.to_str().unwrap()])
        .args(["--duration", seconds, "--out", run_dir.to_str().unwrap()])
        .env("ARMLOOP_BIN_DIR", binaries())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0)
        .spawn()
        .expect("start armloop");
    (child, run_dir)
}

#[test]
fn f11_sigint_to_the_launchers_group_reaches_only_the_launcher_which_stops_the_controller_first() {
    let _s = serial();
    let (child, run_dir) = start_launcher("f11_sigint", "f11-sigint", "20");
    let launcher = child.id();
    let ctl = wait_for_child(launcher, "controller", Duration::from_secs(60));
    let plant = wait_for_child(launcher, "plant-emulator", Duration::from_secs(60));
    let _reaper = Reaper(vec![ctl, plant]);
    std::thread::sleep(Duration::from_millis(1200));
    let group = pgid(launcher);
    let (ctl_group, plant_group) = (pgid(ctl), pgid(plant));
    // What a terminal does on Ctrl-C: SIGINT to every process of the foreground group.
    // SAFETY: kill(2) with a negative pid signals the process group this test created.
    unsafe {
        libc::kill(-group, libc::SIGINT);
    }
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert_ne!(
        ctl_group, group,
        "the controller shares the launcher's process group: a Ctrl-C signals it directly"
    );
    assert_ne!(
        plant_group, group,
        "the plant shares the launcher's process group: a Ctrl-C signals it at the same time as the controller"
    );
    let c = read_json(&run_dir.join("controller-report.json"));
    let p = read_json(&run_dir.join("plant-report.json"));
    assert_eq!(c["end_reason"], "terminated", "{text}");
    assert_eq!(p["driver"]["end_reason"], "terminated", "{text}");
    // Controller first: the plant was still serving while the controller sent its last
    // commands (the brake commands of its way out): it took every command the controller
    // sent, and served braked ticks afterwards. Stopped at once, the plant ends within a tick
    // of the signal and misses the brake commands the controller sends over its next 5 ms.
    let sent = num(&c, "ipc.command_frames");
    let taken = num(&p, "driver.command_frames") + num(&p, "driver.command_frames_lost");
    assert!(
        taken >= sent,
        "the plant stopped before the controller's last commands: it took {taken} of {sent}\n{text}"
    );
    assert!(
        num(&p, "driver.braked_ticks") > 0.0,
        "the plant served no braked tick after the controller's brake commands"
    );
}

#[test]
fn f11_a_killed_launcher_stops_both_daemons_within_2_s_and_the_plant_brakes() {
    let _s = serial();
    let (mut child, run_dir) = start_launcher("f11_sigkill", "f11-sigkill", "30");
    let launcher = child.id();
    let ctl = wait_for_child(launcher, "controller", Duration::from_secs(60));
    let plant = wait_for_child(launcher, "plant-emulator", Duration::from_secs(60));
    let _reaper = Reaper(vec![ctl, plant]);
    std::thread::sleep(Duration::from_millis(1200));
    let killed = Instant::now();
    kill(launcher, libc::SIGKILL);
    child.wait().unwrap();
    // Bound: the daemons' SIGTERM paths take a few ms (brake tail, reports); 2 s leaves room
    // for a stalled host without letting a daemon that ignores its parent's death pass.
    while (alive(ctl) || alive(plant)) && killed.elapsed() < Duration::from_secs(2) {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(
        !alive(ctl) && !alive(plant),
        "2 s after the launcher's SIGKILL: controller alive {}, plant alive {}",
        alive(ctl),
        alive(plant)
    );
    // Both ended on their termination path (not killed): the plant safe-stopped its hardware
    // (the driver's way out) and the controller sent its brake commands.
    let p = read_json(&run_dir.join("plant-report.json"));
    assert_eq!(p["driver"]["end_reason"], "terminated");
    let c = read_json(&run_dir.join("controller-report.json"));
    assert_eq!(c["end_reason"], "terminated");
}
