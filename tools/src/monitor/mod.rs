//! `armloop monitor [ARM]`: the live monitor of one arm or of every live arm (a ratatui
//! terminal UI fed by subscribing to the arm's telemetry, status and events channels, its
//! keys sent as control requests), and `--once --json`, one snapshot for scripts (README,
//! Live monitor).

pub mod app;
pub mod arm_view;
mod draw;
pub mod error;
pub mod feed;
pub mod gaps;
pub mod snapshot;
pub mod tui;
pub mod window;

pub use error::MonitorError;

/// `armloop monitor`: the terminal UI, or with `once` the JSON snapshot.
pub fn command(arm: Option<&str>, once: bool) -> std::process::ExitCode {
    if once {
        snapshot::command(arm)
    } else {
        tui::command(arm)
    }
}
