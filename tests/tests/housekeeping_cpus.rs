//! Issue 15: the daemons' non-real-time threads (telemetry and log writers, the peer watch, the
//! notifier) run on the housekeeping CPUs, never beside the controller's loop on its CPU,
//! and a scenario's own `housekeeping_cpus` is obeyed. Read from the real daemons' threads in
//! /proc while an `armloop run` is under way.

use armloop_tests::*;
use std::process::{Command, Stdio};
use std::time::Duration;

/// (thread name, CPUs it may run on) of every thread of one process.
type Threads = Vec<(String, Vec<usize>)>;

/// The [`Threads`] of process `pid`.
fn threads_of(pid: u32) -> Threads {
    let mut out = Vec::new();
    for t in std::fs::read_dir(format!("/proc/{pid}/task"))
        .unwrap()
        .flatten()
    {
        let (Ok(comm), Ok(status)) = (
            std::fs::read_to_string(t.path().join("comm")),
            std::fs::read_to_string(t.path().join("status")),
        ) else {
            continue; // the thread ended meanwhile
        };
        let list = status
            .lines()
            .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
            .unwrap()
            .trim()
            .to_string();
        let cpus = tools::doctor::parse_cpu_list(&list).expect("a CPU list in /proc");
        out.push((comm.trim().to_string(), cpus));
    }
    out
}

/// Runs the host-tolerant default scenario, edited by `edits`, for 6 s; while it runs, returns
/// the threads of (controller, plant) after the loops have started.
fn threads_during_run(name: &str, edits: &[(&str, &str)]) -> (Threads, Threads) {
    let dir = scratch(name);
    let scenario = default_tolerant_scenario(&dir, "scenario", edits);
    let child = Command::new(bin("armloop"))
        .args(["run", "--scenario", scenario.to_str().unwrap()])
        .args([
            "--duration",
            "6",
            "--out",
            dir.join("run").to_str().unwrap(),
        ])
        .env("ARMLOOP_BIN_DIR", binaries())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start armloop");
    let plant = wait_for_child(child.id(), "plant-emulator", Duration::from_secs(60));
    let ctl = wait_for_child(child.id(), "controller", Duration::from_secs(60));
    // Past the set-up of both loops (the controller waits for the plant's first frame).
    std::thread::sleep(Duration::from_millis(2000));
    let seen = (threads_of(ctl), threads_of(plant));
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "the run failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    seen
}

/// Asserts the loop thread (named as its process) is pinned to `loop_cpu` and every other
/// thread may run on exactly `housekeeping`.
fn assert_placed(
    who: &str,
    threads: &[(String, Vec<usize>)],
    loop_cpu: usize,
    housekeeping: &[usize],
) {
    let loops: Vec<_> = threads.iter().filter(|(n, _)| n == who).collect();
    assert_eq!(
        loops.len(),
        1,
        "{who}: one loop thread expected: {threads:?}"
    );
    assert_eq!(
        loops[0].1,
        vec![loop_cpu],
        "{who}'s loop thread: {threads:?}"
    );
    let helpers: Vec<_> = threads.iter().filter(|(n, _)| n != who).collect();
    assert!(
        !helpers.is_empty(),
        "{who} has no helper threads: {threads:?}"
    );
    for (name, cpus) in helpers {
        assert_eq!(
            cpus, housekeeping,
            "{who}'s thread `{name}` may run on CPUs {cpus:?}, not the housekeeping set {housekeeping:?}"
        );
    }
}

#[test]
fn helper_threads_stay_off_the_controllers_cpu_by_default() {
    let _s = serial();
    let cpus = armloop_rt::allowed_cpus();
    if !(cpus.contains(&0) && cpus.contains(&1)) {
        eprintln!("skipped: the default scenario pins its loops to CPUs 0 and 1, this host allows {cpus:?}");
        return;
    }
    let (ctl, plant) = threads_during_run("housekeeping_default", &[]);
    // The default scenario: controller loop on CPU 1, plant loop on CPU 0. The helpers go to
    // the CPUs neither loop uses or, on a 2-CPU host, to every CPU but the controller's.
    let free: Vec<usize> = cpus.iter().copied().filter(|&c| c > 1).collect();
    let housekeeping = if free.is_empty() { vec![0] } else { free };
    assert_placed("controller", &ctl, 1, &housekeeping);
    assert_placed("plant-emulator", &plant, 0, &housekeeping);
}

#[test]
fn a_scenarios_housekeeping_cpus_are_obeyed() {
    let _s = serial();
    let cpus = armloop_rt::allowed_cpus();
    if !(cpus.contains(&0) && cpus.contains(&1)) {
        eprintln!("skipped: the default scenario pins its loops to CPUs 0 and 1, this host allows {cpus:?}");
        return;
    }
    // The opposite of the default on a 2-CPU host: both daemons' helpers on CPU 1.
    let (ctl, plant) = threads_during_run(
        "housekeeping_set",
        &[
            (
                "[rt.controller]\n",
                "[rt.controller]\nhousekeeping_cpus = [1]\n",
            ),
            ("[rt.plant]\n", "[rt.plant]\nhousekeeping_cpus = [1]\n"),
        ],
    );
    assert_placed("controller", &ctl, 1, &[1]);
    assert_placed("plant-emulator", &plant, 0, &[1]);
}
