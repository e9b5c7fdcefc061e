//! Finding 15: another local user is kept off an arm's channels by the file modes themselves,
//! not only because the real controller already holds the one publisher slot. With a plant
//! serving and NO controller running, the user `nobody` tries to publish commands twice: with
//! the real controller binary (armloop's own root check refuses it) and with raw iceoryx2 calls
//! from this test binary re-executed as `nobody` (only the operating system's permissions stand
//! in its way). The root's and the shared-memory files' group/other bits are checked too.

use armloop_tests::*;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::os::unix::process::CommandExt;
use std::process::{Command, Stdio};
use std::time::Duration;

const NOBODY: u32 = 65534;
/// Set in the child this test starts as `nobody`.
const CHILD_ENV: &str = "ARMLOOP_F15_CHILD";

/// iceoryx2's shared-memory segments of the current root, as (name, mode, owner).
fn shm_modes(prefix: &str) -> Vec<(String, u32, u32)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/dev/shm").unwrap().flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with(prefix) {
            let m = e.metadata().unwrap();
            out.push((name, m.permissions().mode() & 0o777, m.uid()));
        }
    }
    out
}

/// The child's part, as `nobody`: raw iceoryx2, no armloop checks. Prints what happened at each
/// step and exits 0 only if a command was sent on the plant's command channel.
#[test]
#[ignore = "the child of f15_another_user_cannot_publish_to_a_serving_plant_without_a_controller"]
fn f15_child_raw_publish_attempt() {
    use ipc_types::iceoryx2::prelude::*;
    let Ok(arm) = std::env::var(CHILD_ENV) else {
        return;
    };
    let node = match NodeBuilder::new()
        .config(&armloop_ipc_config())
        .create::<ipc::Service>()
    {
        Ok(n) => n,
        Err(e) => {
            println!("REFUSED at node creation: {e:?}");
            std::process::exit(3);
        }
    };
    let name = ServiceName::new(&format!("hil/{arm}/command")).unwrap();
    let service = match node
        .service_builder(&name)
        .publish_subscribe::<ipc_types::CommandFrame>()
        .open()
    {
        Ok(s) => s,
        Err(e) => {
            println!("REFUSED at service open: {e:?}");
            std::process::exit(3);
        }
    };
    let publisher = match service.publisher_builder().create() {
        Ok(p) => p,
        Err(e) => {
            println!("REFUSED at publisher creation: {e:?}");
            std::process::exit(3);
        }
    };
    let mut c = ipc_types::CommandFrame::zeroed();
    c.header.sequence = 1;
    c.flags = ipc_types::command_flags::ENABLE | ipc_types::command_flags::REARM;
    match publisher.send_copy(c) {
        Ok(_) => {
            println!("SENT a command as nobody");
            std::process::exit(0);
        }
        Err(e) => {
            println!("REFUSED at send: {e:?}");
            std::process::exit(3);
        }
    }
}

#[test]
#[cfg_attr(
    not(armloop_root),
    ignore = "needs root: runs the intruder as user `nobody`"
)]
fn f15_another_user_cannot_publish_to_a_serving_plant_without_a_controller() {
    let _s = serial();
    assert_eq!(unsafe { libc::geteuid() }, 0, "must start as root");
    let root = std::env::var(IPC_ROOT_ENV).unwrap();
    let arm = "f15-user";
    let dir = scratch("f15_other_user");
    let scenario = default_scenario_with_arm(&dir, arm);
    let out = dir.join("plant");
    let mut plant = Daemon(
        plant_command(&scenario, &out)
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    std::thread::sleep(Duration::from_millis(1500));

    // What the plant made: the root and everything under it owner-only for writing, the root
    // itself closed to everyone else; the shared-memory segments owner-only.
    let root_mode = std::fs::metadata(&root).unwrap().permissions().mode() & 0o777;
    assert_eq!(
        root_mode & 0o077,
        0,
        "the root {root} is open to group or others: {root_mode:o}"
    );
    let mut stack = vec![std::path::PathBuf::from(&root)];
    while let Some(p) = stack.pop() {
        let m = std::fs::symlink_metadata(&p).unwrap();
        let mode = m.permissions().mode() & 0o777;
        assert_eq!(
            mode & 0o022,
            0,
            "{} is writable by group or others: {mode:o}",
            p.display()
        );
        if m.is_dir() {
            stack.extend(std::fs::read_dir(&p).unwrap().flatten().map(|e| e.path()));
        }
    }
    let prefix = ipc_prefix_of(&format!("{}/", root.trim_end_matches('/')));
    let modes = shm_modes(&prefix);
    assert!(
        modes.iter().any(|(n, _, _)| !n.ends_with(".global_mgmt")),
        "no shared-memory segments of the root found (prefix {prefix}): {modes:?}"
    );
    for (name, mode, uid) in &modes {
        assert_eq!(*uid, 0, "{name} is not root's");
        if !name.ends_with(".global_mgmt") {
            assert_eq!(
                mode & 0o077,
                0,
                "{name} is open to group or others: {mode:o}"
            );
        }
    }

    // 1. `nobody` runs the real controller on the serving plant's arm and root.
    let ctl = controller_command(&scenario, &std::env::temp_dir().join("armloop-f15-ctl"))
        .uid(NOBODY)
        .gid(NOBODY)
        .env(IPC_ROOT_ENV, &root)
        .current_dir("/")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&ctl.stderr);
    assert_ne!(
        ctl.status.code(),
        Some(0),
        "nobody ran a controller: {stderr}"
    );
    assert!(
        stderr.contains("controller: error") && stderr.contains(root.trim_end_matches('/')),
        "nobody's controller did not fail on the root: {stderr}"
    );

    // 2. `nobody` tries raw iceoryx2, without armloop's checks.
    let child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "f15_child_raw_publish_attempt",
            "--ignored",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env(CHILD_ENV, arm)
        .env(IPC_ROOT_ENV, &root)
        .uid(NOBODY)
        .gid(NOBODY)
        .current_dir("/")
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&child.stdout),
        String::from_utf8_lossy(&child.stderr)
    );
    assert_ne!(
        child.status.code(),
        Some(0),
        "nobody sent a command on root's arm:\n{text}"
    );
    assert!(
        text.contains("REFUSED at"),
        "the child did not run:\n{text}"
    );

    // The evidence, for the record: where the operating system stopped `nobody`.
    eprintln!(
        "nobody's raw iceoryx2 attempt: {}",
        text.lines().find(|l| l.contains("REFUSED")).unwrap_or("")
    );
    plant.stop();
    let report = read_json(&out.join("plant-report.json"));
    assert_eq!(
        num(&report, "driver.command_frames"),
        0.0,
        "the plant took a command: {}",
        report["driver"]
    );
}

/// Rows of the moved test: the run, its scenario made tolerant of host stalls.
fn start_run(name: &str, arm: &str, seconds: &str) -> (std::process::Child, std::path::PathBuf) {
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
        .spawn()
        .expect("start armloop");
    (child, run_dir)
}

/// Moved from the former fault_injection.rs. With the real controller running, `nobody` is
/// refused too; the test above is the one that shows the file modes, not the taken publisher
/// slot, do it.
#[test]
#[cfg_attr(
    not(armloop_root),
    ignore = "needs root: starts an intruder controller as user `nobody` (runuser)"
)]
fn another_local_user_cannot_publish_commands() {
    let _s = serial();
    assert_eq!(
        unsafe { libc::geteuid() },
        0,
        "this test runs the intruder as `nobody` and must start as root"
    );
    let (child, run_dir) = start_run("other_user", "fi-user", "4");
    wait_for_child(child.id(), "controller", Duration::from_secs(60));
    std::thread::sleep(Duration::from_millis(800));

    let scenario = std::env::temp_dir().join("armloop-fi-user-scenario.toml");
    std::fs::copy(run_dir.join("scenario.toml"), &scenario).unwrap();
    std::fs::set_permissions(&scenario, std::fs::Permissions::from_mode(0o644)).unwrap();
    let out = Command::new("runuser")
        .args(["-u", "nobody", "--"])
        .arg(bin("controller"))
        .args(["--scenario", scenario.to_str().unwrap()])
        .env(IPC_ROOT_ENV, std::env::var(IPC_ROOT_ENV).unwrap())
        .current_dir("/")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(
        out.status.code(),
        Some(0),
        "nobody could run a controller on root's arm: {stderr}"
    );
    assert!(stderr.contains("controller: error"), "{stderr}");

    let out = child.wait_with_output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(out.status.code(), Some(0), "{text}");
    let s = read_json(&run_dir.join("summary.json"));
    assert!(
        s["safety"]["events"].as_array().unwrap().is_empty(),
        "{}",
        s["safety"]["events"]
    );
    assert_eq!(num(&s, "ipc.frames_lost"), 0.0);
    let _ = std::fs::remove_file(&scenario);
}
