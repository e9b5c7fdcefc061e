//! The two controller-side tables that are not a law's: the actuator interface the controller
//! commands (`[controller.actuator]`), and 001 eq. (7)'s disturbance (`[plant.disturbance]`,
//! also the table a law that cancels it reads).

use crate::checks::{all_finite, all_non_negative, non_negative};
use crate::error::ScenarioError;
use serde::{Deserialize, Serialize};

/// A known disturbance model tau_d = k(t) sign(q'), k_n(t) = A_n sin(omega t + phase) (001 eq. (7)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceConfig {
    /// A_n (N m), per joint.
    pub amplitude: [f64; 2],
    /// omega (rad/s).
    pub omega_rad_s: f64,
    /// Phase (rad).
    #[serde(default)]
    pub phase_rad: f64,
    /// sign(q') is evaluated as tanh(q' / this) (rad/s) so that the integrator sees a
    /// continuous right-hand side; 0 = the hard sign.
    #[serde(default = "default_sign_smoothing")]
    pub sign_smoothing_rad_s: f64,
}

fn default_sign_smoothing() -> f64 {
    1e-3
}

impl DisturbanceConfig {
    /// The disturbance model these settings describe (the one the plant and the laws share).
    pub fn model(&self) -> arm_model::Disturbance {
        arm_model::Disturbance::new(
            arm_model::Vec2::new(self.amplitude[0], self.amplitude[1]),
            self.omega_rad_s,
            self.phase_rad,
            self.sign_smoothing_rad_s,
        )
    }

    /// Checks the table found at `field` (e.g. "plant.disturbance").
    pub fn validate(&self, field: &str, file: &str) -> Result<(), ScenarioError> {
        let d = self;
        all_non_negative(file, &format!("{field}.amplitude"), &d.amplitude, "N m")?;
        non_negative(
            file,
            &format!("{field}.omega_rad_s"),
            d.omega_rad_s,
            "rad/s",
        )?;
        all_finite(file, &format!("{field}.phase_rad"), &[d.phase_rad], "rad")?;
        non_negative(
            file,
            &format!("{field}.sign_smoothing_rad_s"),
            d.sign_smoothing_rad_s,
            "rad/s",
        )
    }
}

/// `[controller.actuator]`: what the controller commands. The controller knows the rig's
/// actuator interface from the scenario, not whether an emulator or a real drive is there.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "command", rename_all = "snake_case", deny_unknown_fields)]
pub enum ActuatorConfig {
    /// Joint torques (N m).
    #[default]
    JointTorque,
    /// Motor currents (A): i_ref = tau / (gear_ratio K_tn), 002 eq. (4.11).
    MotorCurrent {
        /// K_tn, the nominal torque constant (N m/A).
        torque_constant: f64,
        /// The nominal gear ratio (motor turns per joint turn).
        gear_ratio: f64,
    },
}
