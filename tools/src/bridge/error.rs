//! Why `armloop bridge` could not start or stopped, one line each.

use super::encoding::NameError;
use thiserror::Error;

/// `reason` on one line: zenoh's and json5's messages can span several (a source excerpt).
pub fn one_line(reason: impl std::fmt::Display) -> String {
    reason
        .to_string()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && *l != "|")
        .collect::<Vec<_>>()
        .join(" ")
}

/// A failed bridge.
#[derive(Debug, Error)]
pub enum BridgeError {
    /// An endpoint that is not `tcp/<host>:<port>` or `tls/<host>:<port>`.
    #[error("bad endpoint `{endpoint}` ({flag}): {reason}")]
    Endpoint {
        flag: &'static str,
        endpoint: String,
        reason: String,
    },
    /// No endpoint at all: with scouting off the bridge would reach nobody.
    #[error("no endpoint: give --listen ENDPOINT or --connect ENDPOINT (or listen/connect endpoints in --config); multicast scouting is off, so without one nobody can reach the bridge")]
    NoEndpoint,
    /// The `--config` file could not be read.
    #[error("cannot read the zenoh config {path}: {reason}")]
    ConfigRead { path: String, reason: String },
    /// The `--config` file is not a zenoh json5 configuration.
    #[error("the zenoh config {path} is not valid: {reason}")]
    ConfigInvalid { path: String, reason: String },
    /// A flag's value could not be put into the zenoh configuration.
    #[error("zenoh config `{key}`: {reason}")]
    ConfigKey { key: String, reason: String },
    /// zenoh would not open its session (an address in use, an endpoint it cannot listen on).
    #[error("cannot open the zenoh session: {reason}")]
    Open { reason: String },
    /// A publisher could not be declared.
    #[error("cannot declare the zenoh publisher {key}: {reason}")]
    Publisher { key: String, reason: String },
    /// A host or arm name that cannot be a key-expression chunk.
    #[error(transparent)]
    Name(#[from] NameError),
    /// SIGINT/SIGTERM could not be caught.
    #[error("cannot install the signal handlers: {0}")]
    Signals(String),
}
