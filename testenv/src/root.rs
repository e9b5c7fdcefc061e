//! The root gate. Tests that need root (another local user, SCHED_FIFO, network namespaces,
//! apt) carry `#[cfg_attr(not(armloop_root), ignore = "needs root: ...")]`, so a normal user
//! sees them as `ignored, needs root: ...` and counted in cargo test's closing line
//! ("N ignored"), never as a silent pass. The stable test harness has no run-time ignore, so
//! the cfg comes from the crate's build script ([`emit_build_cfg`]), which cargo re-runs when
//! the user changes; a stale cfg (built by one user, run by another) is caught by a test that
//! compares it with the running euid ([`check_gate`]).

/// The cfg a build script sets when it runs as root.
pub const CFG: &str = "armloop_root";

/// Whether this process runs as root (effective uid 0).
pub fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() == 0 }
}

/// For a build script: declares [`CFG`], sets it when building as root, and asks cargo to run
/// the script again when the user changes (su, sudo, runuser and login shells set these).
pub fn emit_build_cfg() {
    println!("cargo::rustc-check-cfg=cfg({CFG})");
    for var in ["USER", "LOGNAME", "HOME", "SUDO_UID"] {
        println!("cargo::rerun-if-env-changed={var}");
    }
    println!("cargo::rerun-if-changed=build.rs");
    if is_root() {
        println!("cargo::rustc-cfg={CFG}");
    }
}

/// Checks that a crate's compile-time gate (`cfg!(armloop_root)` there) matches the running
/// user; the error says how to rebuild.
pub fn check_gate(built_as_root: bool) -> Result<(), String> {
    let root = is_root();
    if built_as_root == root {
        return Ok(());
    }
    // SAFETY: as above.
    let euid = unsafe { libc::geteuid() };
    Err(format!(
        "the root gate was built {} but the tests run as euid {euid}: the root-only tests \
         would be {}; rebuild (`touch tests/build.rs`, or `cargo clean -p armloop-tests`)",
        if built_as_root {
            "as root"
        } else {
            "as a normal user"
        },
        if built_as_root {
            "run and fail"
        } else {
            "ignored although root could run them"
        },
    ))
}
