//! Why `armloop monitor` failed, one line each.

use thiserror::Error;

/// A failed monitor.
#[derive(Debug, Error)]
pub enum MonitorError {
    /// No live controller serves the arm asked for.
    #[error("arm `{arm}` is not live: no controller process for it under this iceoryx2 root (`armloop status` lists the live arms)")]
    NotLive { arm: String },
    /// No arm is live at all.
    #[error("no arm is live under this iceoryx2 root (`armloop up` starts one)")]
    NoArm,
    /// A live arm sent no telemetry within the wait.
    #[error("arm `{arm}` sent no telemetry within {waited_s} s")]
    NoTelemetry { arm: String, waited_s: f64 },
    /// A subscriber could not be created (e.g. the service's subscriber limit is reached).
    #[error("cannot subscribe to {service}: {reason}")]
    Subscribe { service: String, reason: String },
    /// The terminal could not be set up, drawn on or read.
    #[error("terminal: {0}")]
    Terminal(#[from] std::io::Error),
    /// The snapshot could not be encoded.
    #[error("cannot encode the snapshot as JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A remote view failed (endpoint unreachable, no arm seen, ...).
    #[error(transparent)]
    Fleet(#[from] crate::fleet::FleetError),
    /// An iceoryx2 node or service could not be opened.
    #[error(transparent)]
    Ipc(#[from] ipc_types::IpcError),
    /// The SIGTERM/SIGINT handlers could not be installed.
    #[error(transparent)]
    Signals(#[from] armloop_rt::RtError),
}
