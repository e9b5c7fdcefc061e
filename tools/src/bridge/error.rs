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
    /// `--remote-control` with an endpoint that is not TLS.
    #[error("remote control runs over TLS only: endpoint `{endpoint}` is not tls/ADDR:PORT (remote control is refused on it; without --remote-control the bridge only publishes)")]
    RemoteNeedsTls { endpoint: String },
    /// `--remote-control` without the TLS files.
    #[error("--remote-control needs --tls-ca, --tls-cert and --tls-key (mutual TLS: every peer proves a certificate this CA signed)")]
    RemoteNoTlsFiles,
    /// `--remote-control` naming nobody.
    #[error("--remote-control needs at least one --allow-cn NAME: the certificate common names that may send requests")]
    RemoteNobodyAllowed,
    /// An `--allow-cn` name that cannot be a key chunk.
    #[error("--allow-cn `{name}`: a common name here is letters, digits, `.`, `_` and `-` (it is the last chunk of the request's key)")]
    RemoteBadName { name: String },
    /// `--remote-control` with a `--config` file that sets its own access control.
    #[error("--remote-control writes the zenoh access control itself; remove `access_control` from the --config file")]
    RemoteAclInFile,
    /// A TLS file that cannot be used.
    #[error("{0}")]
    Tls(String),
    /// The remote-control queryable of an arm could not be declared.
    #[error("cannot declare the zenoh queryable {key}: {reason}")]
    Queryable { key: String, reason: String },
    /// SIGINT/SIGTERM could not be caught.
    #[error("cannot install the signal handlers: {0}")]
    Signals(String),
}
