//! The driver side of the contract: the [`Hardware`] trait a plant implements (the emulator
//! is one; a real arm's driver is another) with its documented contract, the one driver tick
//! ([`DriverCore`]) that every run uses (daemon, `armloop simulate`, the paper runs), the
//! daemon's loop that serves the sensor and command channels with it, the conformance suite
//! every backend must pass, and a small mock backend; the Dynamixel backend and the
//! `hw-driver` process that serves it ([`daemon`]).

mod command_guard;
pub mod conformance;
mod core;
mod counts;
pub mod daemon;
mod daemon_report;
mod driver_loop;
pub mod dynamixel;
mod error;
mod hardware;
pub mod live_report;
pub mod mock;
mod options;
pub mod replay;
mod report;
mod sensor_frame;
pub mod timing_log;

pub use crate::core::{
    CoreConfig, CoreCounters, DriverCore, Port, TickReport, TickTime, EVENT_CAPACITY,
    INVALID_COMMAND_LIMIT, INVALID_COMMAND_WINDOW, T0_NS,
};
pub use command_guard::{BrakeCause, CommandGuard, Decision, DriveState};
pub use counts::DriverCounts;
pub use daemon_report::{BusEventRecord, BusReport, HwDriverReport};
pub use driver_loop::{run_driver, run_driver_with, DriverConfig};
pub use error::{DriverError, HwError, Severity};
pub use hardware::{
    sensors, Actuation, ActuatorLimits, Capabilities, Hardware, ModeSet, ReadOutcome, Sample,
    SensorReading, AUX_LEN,
};
pub use options::{allow_injection, BackendKind, DriverOptions, InjectionRefused};
pub use report::DriverReport;
pub use sensor_frame::sensor_frame;
