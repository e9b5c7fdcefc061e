//! The driver side of the contract: the [`Hardware`] trait a plant implements (the emulator
//! is one; a real arm's driver is another), and the one driver loop that serves the sensor and
//! command channels for any implementation: periodic tick, frame validation, command timeout,
//! brake, and the driver-side report. A real driver writes only the three trait methods.

mod command_guard;
mod driver_loop;
mod error;
mod hardware;
mod options;
mod report;
pub mod timing_log;

pub use command_guard::{BrakeCause, CommandGuard, Decision, DriveState};
pub use driver_loop::{run_driver, run_driver_with, sensor_frame, DriverConfig};
pub use error::{DriverError, HwError};
pub use hardware::{Actuation, Hardware, SensorReading};
pub use options::DriverOptions;
pub use report::DriverReport;
