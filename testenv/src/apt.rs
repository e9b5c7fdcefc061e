//! Debian packages a test needs: installed with `apt-get` when this process is root, else an
//! error naming the package (a normal user cannot install it).

use crate::{lock, root, run, target_dir, ProvisionError};
use std::process::Command;

/// Makes sure Debian's `package` is installed for `what`, judged by `present` (run before and
/// after installing). As root runs `apt-get install`, and when that fails `apt-get update`
/// and a second try (the package lists may be missing or out of date on a fresh machine).
pub fn ensure(what: &str, package: &str, present: impl Fn() -> bool) -> Result<(), ProvisionError> {
    if present() {
        return Ok(());
    }
    if !root::is_root() {
        return Err(ProvisionError::NotRoot {
            what: what.to_string(),
            package: package.to_string(),
        });
    }
    // One test process at a time: the next one finds the package installed.
    let _lock = lock::exclusive(&target_dir().join("apt.lock"))?;
    if present() {
        return Ok(());
    }
    let mut ran = install(package)?;
    if !ran.ok {
        run::run(apt().arg("update"), "apt-get update")?;
        ran = install(package)?;
    }
    if ran.ok && present() {
        return Ok(());
    }
    Err(ProvisionError::AptInstall {
        package: package.to_string(),
        status: if ran.ok {
            format!("installed, but {what} still does not work")
        } else {
            ran.status
        },
        output: ran.tail,
    })
}

fn apt() -> Command {
    let mut c = Command::new("apt-get");
    c.env("DEBIAN_FRONTEND", "noninteractive")
        .args(["-q", "-y", "-o", "DPkg::Lock::Timeout=300"]);
    c
}

fn install(package: &str) -> Result<run::Ran, ProvisionError> {
    run::run(
        apt().args(["install", "--no-install-recommends", package]),
        &format!("apt-get install {package}"),
    )
}
