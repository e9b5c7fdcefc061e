//! Typed errors of the driver side.

use thiserror::Error;

/// A failure of the hardware behind [`crate::Hardware`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum HwError {
    /// A sensor could not be read.
    #[error("HwError::SensorRead: {0}")]
    SensorRead(&'static str),
    /// An actuator refused the command.
    #[error("HwError::ActuatorWrite: {0}")]
    ActuatorWrite(&'static str),
    /// The command's mode is not one this hardware can apply.
    #[error("HwError::UnsupportedMode: {0}")]
    UnsupportedMode(&'static str),
}

/// Why the driver loop could not start or had to stop.
#[derive(Debug, Error)]
pub enum DriverError {
    /// Channels could not be opened (a second driver for the same arm is refused here).
    #[error(transparent)]
    Ipc(#[from] ipc_types::IpcError),
    /// The schedule could not be built.
    #[error(transparent)]
    Rt(#[from] armloop_rt::RtError),
    /// The hardware failed while running; it was safe-stopped.
    #[error("the hardware failed and was safe-stopped: {0}")]
    Hardware(#[from] HwError),
}
