//! `armloop monitor [ARM]`: the live monitor of one arm or of every live arm (a ratatui
//! terminal UI fed by subscribing to the arm's telemetry, status and events channels, its
//! keys sent as control requests), and `--once --json`, one snapshot for scripts (README,
//! Live monitor). With `--zenoh ENDPOINT` the same views of every arm a bridge reaches
//! (crate::monitor::zenoh_feed; README, Across machines).

pub mod app;
pub mod arm_view;
mod draw;
pub mod error;
pub mod feed;
pub mod gaps;
pub mod snapshot;
pub mod source;
pub mod tui;
pub mod window;
pub mod zenoh_feed;

pub use error::MonitorError;

/// `armloop monitor`: the terminal UI, or with `once` the JSON snapshot; of this host's arms,
/// or with `zenoh` of every arm the bridge at that endpoint reaches.
pub fn command(
    arm: Option<&str>,
    once: bool,
    zenoh: Option<&str>,
    tls: Option<&crate::fleet::TlsFiles>,
) -> std::process::ExitCode {
    let source = match zenoh {
        None => source::Source::Local,
        Some(endpoint) => match zenoh_feed::ZenohSource::connect(endpoint, tls) {
            Ok(z) => source::Source::Zenoh(Box::new(z)),
            Err(e) => {
                eprintln!("armloop monitor: {e}");
                return std::process::ExitCode::from(1);
            }
        },
    };
    if once {
        snapshot::command(source, arm)
    } else {
        tui::command(source, arm)
    }
}
