//! Validation of the common part of `[controller]`: the law's name (the law itself is the
//! registry's), the velocity estimator and the actuator interface.

use crate::checks::{invalid, positive};
use crate::error::ScenarioError;
use crate::law_config::ActuatorConfig;
use crate::schema::{ControllerConfig, VelocityEstimatorConfig};

pub(crate) fn validate_controller(c: &ControllerConfig, file: &str) -> Result<(), ScenarioError> {
    if c.law.trim().is_empty() {
        return Err(invalid(
            file,
            "controller.law",
            "\"\"",
            "name a law (e.g. \"method1\")",
        ));
    }
    match c.velocity {
        VelocityEstimatorConfig::Observer { bandwidth_hz } => {
            positive(file, "controller.velocity.bandwidth_hz", bandwidth_hz, "Hz")?
        }
        VelocityEstimatorConfig::FilteredDifference { cutoff_hz } => {
            positive(file, "controller.velocity.cutoff_hz", cutoff_hz, "Hz")?
        }
        _ => {}
    }
    if let ActuatorConfig::MotorCurrent {
        torque_constant,
        gear_ratio,
    } = c.actuator
    {
        positive(
            file,
            "controller.actuator.torque_constant",
            torque_constant,
            "N m/A",
        )?;
        positive(file, "controller.actuator.gear_ratio", gear_ratio, "")?;
    }
    Ok(())
}
