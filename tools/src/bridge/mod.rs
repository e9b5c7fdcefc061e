//! `armloop bridge`: the non-real-time process of a host that subscribes to every live arm's
//! telemetry, events and status on iceoryx2 and publishes them on zenoh (README, Across
//! machines). `encoding` is the one implementation of the wire formats, which the remote
//! views decode too.

pub mod arms;
pub mod config;
pub mod decimate;
pub mod encoding;
pub mod error;
pub mod remote;
pub mod remote_server;
pub mod run;

pub use error::BridgeError;
pub use run::command;

/// `--telemetry-hz`: `all` or a positive number of frames a second.
pub fn parse_rate(s: &str) -> Result<decimate::Rate, String> {
    decimate::Rate::parse(s)
        .ok_or_else(|| format!("`{s}` is not `all` nor a positive number of Hz"))
}
