//! Finding the `controller` and `plant-emulator` binaries: beside `armloop`, or named by
//! `ARMLOOP_BIN_DIR`. Under `cargo run` they are (re)built first with the same profile, so
//! `cargo run --release --bin armloop -- run` works on a fresh clone.

use crate::error::ToolError;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The two daemons the launcher starts.
pub const DAEMONS: [&str; 2] = ["plant-emulator", "controller"];

/// The folder holding the daemon binaries, building them first when run by cargo.
pub fn daemon_dir() -> Result<PathBuf, ToolError> {
    if let Some(dir) = std::env::var_os("ARMLOOP_BIN_DIR") {
        let dir = PathBuf::from(dir);
        check_present(&dir)?;
        return Ok(dir);
    }
    let exe = std::env::current_exe().map_err(|e| ToolError::MissingDaemon {
        name: "armloop".to_string(),
        reason: e.to_string(),
    })?;
    let dir = exe
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    if let Some(cargo) = std::env::var_os("CARGO") {
        build_with_cargo(&cargo, &dir)?;
    }
    check_present(&dir)?;
    Ok(dir)
}

fn build_with_cargo(cargo: &std::ffi::OsStr, dir: &Path) -> Result<(), ToolError> {
    // target/<profile>/armloop → build the daemons in the same profile.
    let profile = dir
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("debug")
        .to_string();
    let mut cmd = Command::new(cargo);
    cmd.arg("build").arg("--quiet");
    match profile.as_str() {
        "debug" => {}
        "release" => {
            cmd.arg("--release");
        }
        other => {
            cmd.args(["--profile", other]);
        }
    }
    for d in DAEMONS {
        cmd.args(["-p", d]);
    }
    if let Some(manifest) = std::env::var_os("CARGO_MANIFEST_DIR") {
        cmd.current_dir(manifest);
    }
    let status = cmd.status().map_err(|e| ToolError::MissingDaemon {
        name: DAEMONS.join(", "),
        reason: format!("cannot run cargo to build them: {e}"),
    })?;
    if !status.success() {
        return Err(ToolError::MissingDaemon {
            name: DAEMONS.join(", "),
            reason: format!("`cargo build -p controller -p plant-emulator` failed ({status})"),
        });
    }
    Ok(())
}

fn check_present(dir: &Path) -> Result<(), ToolError> {
    for d in DAEMONS {
        let p = dir.join(d);
        if !p.is_file() {
            return Err(ToolError::MissingDaemon {
                name: d.to_string(),
                reason: format!(
                    "{} does not exist; build it with `cargo build --release --bin {d}` or set ARMLOOP_BIN_DIR",
                    p.display()
                ),
            });
        }
    }
    Ok(())
}
