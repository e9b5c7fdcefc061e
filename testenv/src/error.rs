//! The one error of test provisioning: what is missing, why, and what to do about it.

use std::path::PathBuf;
use thiserror::Error;

/// Why the tests' prerequisites could not be provisioned.
#[derive(Debug, Error)]
pub enum ProvisionError {
    /// No `python3` on PATH, and it could not be installed.
    #[error("ProvisionError::PythonAbsent: no `python3` on PATH ({detail}); install Debian's `python3` and `python3-venv` (as root the tests do it themselves)")]
    PythonAbsent { detail: String },
    /// `python3 -m venv` does not work (Debian ships `venv`/`ensurepip` separately).
    #[error("ProvisionError::VenvModuleAbsent: `{python} -m venv` cannot create {dir}: install Debian's `python3-venv` (as root the tests do it themselves); it said:\n{output}")]
    VenvModuleAbsent {
        python: String,
        dir: PathBuf,
        output: String,
    },
    /// `pip install -r` failed, typically because the registry cannot be reached.
    #[error("ProvisionError::PipInstall: `pip install -r {requirements}` into {dir} failed ({status}): is the Python package registry reachable? pip's last lines:\n{output}")]
    PipInstall {
        requirements: PathBuf,
        dir: PathBuf,
        status: String,
        output: String,
    },
    /// A Debian package a test needs is not installed and this process is not root.
    #[error("ProvisionError::NotRoot: {what} needs Debian's `{package}`, which is not installed; only root can install it (`apt-get install {package}`; run the tests as root and they do it themselves)")]
    NotRoot { what: String, package: String },
    /// `apt-get install` failed.
    #[error("ProvisionError::AptInstall: `apt-get install {package}` failed ({status}); its last lines:\n{output}")]
    AptInstall {
        package: String,
        status: String,
        output: String,
    },
    /// A file or a process could not be used.
    #[error("ProvisionError::Io: {what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
}

impl ProvisionError {
    /// An [`ProvisionError::Io`] about `what`.
    pub(crate) fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io {
            what: what.into(),
            source,
        }
    }
}
