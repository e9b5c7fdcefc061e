//! Finding 10: the iceoryx2 root is held to armloop's access model (one user owns it, nobody
//! else may write it). The real daemons, on a private root (`ARMLOOP_IPC_ROOT`), must refuse
//! to start when the root is owned by another user or writable by group or others, naming
//! the path and the fix.

use armloop_tests::*;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::time::Duration;

/// How long a refusal may take: the daemons check the root before anything else.
const WITHIN: Duration = Duration::from_secs(5);

/// Both daemons, on `root`, must refuse at start; every stderr must name `names` and contain
/// each of `needles`.
fn both_refuse(case: &str, root: &Path, names: &Path, needles: &[&str]) {
    let dir = scratch(case);
    let scenario = default_scenario_with_arm(&dir, case);
    for (who, mut cmd) in [
        (
            "plant-emulator",
            plant_command(&scenario, &dir.join("plant")),
        ),
        (
            "controller",
            controller_command(&scenario, &dir.join("ctl")),
        ),
    ] {
        cmd.env(IPC_ROOT_ENV, root);
        let stderr = refused_at_start(cmd, WITHIN).unwrap_or_else(|e| {
            panic!(
                "{who} did not refuse the unsafe iceoryx2 root {}: {e}",
                root.display()
            )
        });
        let shown = names.display().to_string();
        assert!(
            stderr.contains(&shown),
            "{who}'s error does not name {shown}:\n{stderr}"
        );
        for n in needles {
            assert!(stderr.contains(n), "{who}'s error lacks `{n}`:\n{stderr}");
        }
    }
}

#[test]
#[cfg_attr(
    not(armloop_root),
    ignore = "needs root: gives the root directory to the user `nobody` (chown)"
)]
fn f10_foreign_owned_root_is_refused() {
    let _s = serial();
    let root = private_ipc_root("f10_foreign_owned_root_is_refused");
    std::fs::create_dir_all(&root).unwrap();
    std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o700)).unwrap();
    let c = std::ffi::CString::new(root.to_str().unwrap()).unwrap();
    // SAFETY: chown(2) on a path we just created, with a valid C string.
    let rc = unsafe { libc::chown(c.as_ptr(), 65534, 65534) };
    assert_eq!(rc, 0, "chown to nobody failed");
    both_refuse(
        "f10-foreign",
        &root,
        &root,
        &["owned by uid 65534", "ARMLOOP_IPC_ROOT"],
    );
    remove_ipc_root(&root);
}

#[test]
fn f10_world_writable_root_is_refused() {
    let _s = serial();
    // The root itself world-writable.
    let root = private_ipc_root("f10_world_writable_root_is_refused");
    std::fs::create_dir_all(&root).unwrap();
    std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o777)).unwrap();
    both_refuse(
        "f10-world",
        &root,
        &root,
        &["writable by group or others (mode 777)", "chmod"],
    );
    remove_ipc_root(&root);

    // A root of the right mode whose `services` folder is group-writable.
    let root = private_ipc_root("f10_world_writable_root_is_refused/sub");
    std::fs::create_dir_all(root.join("services")).unwrap();
    std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o700)).unwrap();
    std::fs::set_permissions(
        root.join("services"),
        std::fs::Permissions::from_mode(0o775),
    )
    .unwrap();
    both_refuse(
        "f10-world-sub",
        &root,
        &root.join("services"),
        &["writable by group or others (mode 775)"],
    );
    remove_ipc_root(&root);
}

#[test]
fn f10_a_fresh_private_root_is_created_owner_only_and_used() {
    let _s = serial();
    let root = std::path::PathBuf::from(std::env::var(IPC_ROOT_ENV).unwrap());
    assert!(!root.exists());
    let dir = scratch("f10_fresh_root");
    let scenario = default_scenario_with_arm(&dir, "f10-fresh");
    let mut plant = Daemon(
        plant_command(&scenario, &dir.join("plant"))
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap(),
    );
    let start = std::time::Instant::now();
    while !root.join("services").exists() && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let mode = std::fs::metadata(&root)
        .map(|m| m.permissions().mode() & 0o777)
        .unwrap_or_else(|e| panic!("the plant made no root at {}: {e}", root.display()));
    assert_eq!(mode, 0o700, "the root is not owner-only");
    let services: Vec<_> = std::fs::read_dir(root.join("services"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    assert!(
        !services.is_empty(),
        "the plant's services are not under its root"
    );
    plant.stop();
    remove_ipc_root(&root);
}
