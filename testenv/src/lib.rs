//! What the tests need beyond the Rust toolchain, provisioned by the tests themselves so that
//! `cargo test --workspace --release` alone passes on a fresh machine: a Python virtual
//! environment built from the pinned `tools/verify/requirements.txt` under the target dir
//! ([`python`]), Debian packages installed with `apt-get` when running as root ([`apt`]), and
//! the gate that reports root-only tests as ignored for a normal user ([`root`]).

pub mod apt;
mod error;
mod fnv;
mod lock;
mod pyenv;
pub mod root;
mod run;

pub use error::ProvisionError;
pub use pyenv::{python, require_python};

use std::path::{Path, PathBuf};

/// The workspace root (this crate sits one level below it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(".."))
}

/// The cargo target dir: `CARGO_TARGET_DIR` when set, else `target/` in the workspace.
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"))
}
