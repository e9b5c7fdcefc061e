//! The controller: a hard-periodic loop that reads the newest sensor frame, runs the control
//! law against the reference, publishes a command, and records timing, all without allocating,
//! locking or writing files on the loop path. Laws, trajectories and estimators are plain
//! library code with a `step`, shared with the offline simulator.

pub mod actuator;
pub mod cycle;
pub mod cycle_output;
pub mod deadline;
pub mod error;
pub mod joint_reference;
pub mod laws;
pub mod limits;
pub mod live_report;
pub mod plan;
pub mod report;
pub mod runtime;
pub mod safety;
pub mod service;
pub mod telemetry;
pub mod timing;
pub mod tracking;
pub mod trajectory;
pub mod trigger;
pub mod velocity;
pub mod watchdog;

pub use cycle::{ControllerCycle, CycleOutput};
pub use error::ControllerError;
pub use report::ControllerReport;
