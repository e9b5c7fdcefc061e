//! Typed errors of the plant emulator.

use thiserror::Error;

/// Why the emulator or its replay could not run.
#[derive(Debug, Error)]
pub enum PlantError {
    /// The scenario or arm file is invalid.
    #[error(transparent)]
    Scenario(#[from] scenarios::ScenarioError),
    /// The arm file is invalid.
    #[error(transparent)]
    Arm(#[from] arm_model::ParamError),
    /// The driver loop failed.
    #[error(transparent)]
    Driver(#[from] hw_driver::DriverError),
    /// The real-time plumbing failed.
    #[error(transparent)]
    Rt(#[from] armloop_rt::RtError),
    /// A replay input is malformed.
    #[error("{file}: {reason}")]
    Input { file: String, reason: String },
    /// An output could not be written.
    #[error("{file}: cannot write: {reason}")]
    Output { file: String, reason: String },
}
