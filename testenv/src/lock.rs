//! An exclusive file lock, so that concurrent test processes (cargo test's binaries, nextest's
//! parallel processes) provision the same thing once instead of racing.

use crate::ProvisionError;
use std::fs::File;
use std::os::unix::io::AsRawFd;
use std::path::Path;

/// Held while provisioning; the lock is released when the file is closed.
pub(crate) struct Lock(#[allow(dead_code)] File);

/// Blocks until this process holds the exclusive lock on `path` (created if absent).
pub(crate) fn exclusive(path: &Path) -> Result<Lock, ProvisionError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| ProvisionError::io(format!("cannot create {}", dir.display()), e))?;
    }
    let f = File::create(path)
        .map_err(|e| ProvisionError::io(format!("cannot create {}", path.display()), e))?;
    // SAFETY: flock on a file descriptor we own; released when `f` is closed.
    let rc = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX) };
    if rc != 0 {
        return Err(ProvisionError::io(
            format!("cannot lock {}", path.display()),
            std::io::Error::last_os_error(),
        ));
    }
    Ok(Lock(f))
}
