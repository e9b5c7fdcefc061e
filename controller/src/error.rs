//! Typed errors of the controller.

use thiserror::Error;

/// Why the controller could not start or had to stop.
#[derive(Debug, Error)]
pub enum ControllerError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] scenarios::ScenarioError),
    /// Channels could not be opened; a second controller for the same arm is refused here.
    #[error(transparent)]
    Ipc(#[from] ipc_types::IpcError),
    /// The real-time plumbing failed.
    #[error(transparent)]
    Rt(#[from] armloop_rt::RtError),
    /// The trajectory leaves the arm's workspace.
    #[error("{file}: trajectory: the reference at t = {t_s:.3} s, ({x:.4}, {y:.4}) m, is unreachable: {reason}")]
    Unreachable {
        file: String,
        t_s: f64,
        x: f64,
        y: f64,
        reason: String,
    },
    /// No sensor frame arrived at start-up.
    #[error("no sensor frame on `{service}` within {timeout_s} s: is a plant-emulator or driver running for this arm?")]
    NoPlant { service: String, timeout_s: f64 },
    /// A run-folder file could not be written.
    #[error("{file}: cannot write: {reason}")]
    Output { file: String, reason: String },
    /// A fault-injection flag against a plant that is not the emulator (finding 12).
    #[error("fault injection ({flags}) refused: the plant serving this arm is {plant}, not the emulator (role `plant-emulator`); injection is for emulated arms only")]
    InjectionRefused { flags: String, plant: String },
    /// The real-time loop panicked; the arm was sent BRAKE (finding 7).
    #[error("the real-time loop panicked: {message}; BRAKE was sent to the plant")]
    Panicked { message: String },
    /// The run ended on a latched safety fault.
    #[error("safety fault latched: {kind}: {reason}")]
    Fault { kind: String, reason: String },
}
