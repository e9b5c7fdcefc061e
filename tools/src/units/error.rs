//! Typed errors of `armloop install-units`: each one line naming what and why; when one is
//! returned nothing was written.

use thiserror::Error;

/// Why `armloop install-units` wrote nothing.
#[derive(Debug, Error)]
pub enum UnitsError {
    /// `--user` names no account on this host.
    #[error("UnitsError::UnknownUser: no user `{user}` on this host (getpwnam); create it or pass --user NAME of an existing account")]
    UnknownUser { user: String },
    /// The current user's name could not be read (no `--user` given).
    #[error(
        "UnitsError::NoCurrentUser: cannot name the current user (uid {uid}); pass --user NAME"
    )]
    NoCurrentUser { uid: u32 },
    /// A daemon binary the units start is missing from the binary folder.
    #[error("UnitsError::MissingBinary: {path} is not an executable file; build the daemons (`cargo build --release --bins`) or pass --bin-dir DIR")]
    MissingBinary { path: String },
    /// The binary folder could not be made absolute.
    #[error("UnitsError::BinDir: {dir}: {reason}")]
    BinDir { dir: String, reason: String },
    /// A `--scenario` file cannot be used.
    #[error("UnitsError::BadScenario: {file}: {reason}")]
    BadScenario { file: String, reason: String },
    /// Two `--scenario` files name the same arm.
    #[error("UnitsError::DuplicateArm: {first} and {second} both name arm `{arm}`; one unit instance per arm")]
    DuplicateArm {
        arm: String,
        first: String,
        second: String,
    },
    /// A folder the units or scenarios go into cannot be created or written.
    #[error("UnitsError::Unwritable: cannot write into {dir}: {reason}; nothing was written")]
    Unwritable { dir: String, reason: String },
    /// A folder given on the command line is not absolute (systemd needs absolute paths).
    #[error(
        "UnitsError::RelativePath: {flag} {path}: must be an absolute path (the units name it)"
    )]
    RelativePath { flag: &'static str, path: String },
}
