//! Why a remote view (`armloop status --zenoh`, `armloop monitor --zenoh`) failed, one line
//! each.

use thiserror::Error;

/// A failed remote view.
#[derive(Debug, Error)]
pub enum FleetError {
    /// The endpoint is not a zenoh endpoint, or zenoh refused the configuration built from it.
    #[error("bad zenoh endpoint `{endpoint}`: {reason}")]
    BadEndpoint { endpoint: String, reason: String },
    /// No zenoh session could be opened to the endpoint within the timeout.
    #[error("cannot reach {endpoint} within {timeout_s} s (is `armloop bridge --listen {endpoint}` running there, and the address routable from here?): {reason}")]
    Unreachable {
        endpoint: String,
        timeout_s: f64,
        reason: String,
    },
    /// A subscriber could not be declared on the session.
    #[error("cannot subscribe to {key} on {endpoint}: {reason}")]
    Subscribe {
        key: String,
        endpoint: String,
        reason: String,
    },
    /// The session is up but no arm published its status within the wait.
    #[error("no arm seen through {endpoint} within {waited_s} s (the bridge is reachable but publishes no arm: is one up on its host?)")]
    NoArm { endpoint: String, waited_s: f64 },
    /// The arm asked for published no status within the wait.
    #[error("arm `{arm}` not seen through {endpoint} within {waited_s} s (seen: {seen})")]
    NotSeen {
        arm: String,
        endpoint: String,
        waited_s: f64,
        seen: String,
    },
    /// A TLS file (or the TLS flags together) that cannot be used.
    #[error("TLS {file}: {reason}")]
    Tls { file: String, reason: String },
    /// A remote request over an endpoint that is not TLS.
    #[error("remote control runs over TLS only: `{endpoint}` is not a tls/ADDR:PORT endpoint")]
    NotTls { endpoint: String },
    /// A remote request without the TLS files.
    #[error("remote control needs --tls-ca, --tls-cert and --tls-key (the certificate's CN is who asks)")]
    NoTlsFiles,
    /// A remote request the bridge did not answer.
    #[error("no answer from {target} within {waited_s} s: its bridge serves no remote control (`armloop bridge --remote-control`), or certificate CN `{cn}` is not allowed there (--allow-cn)")]
    NoAnswer {
        target: String,
        waited_s: f64,
        cn: String,
    },
    /// The bridge answered with an error.
    #[error("{target}: {reason}")]
    Refused { target: String, reason: String },
    /// `HOST/ARM` or `ARM` is not a valid name.
    #[error("`{given}` is not an arm: {reason}")]
    BadArm { given: String, reason: String },
}
