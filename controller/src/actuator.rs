//! The actuator interface the controller commands, from the scenario: joint torques, or the
//! Micro-Box rig's motor currents i_ref = tau / (N K_tn) (002 eq. (4.11); the gear ratio N is
//! an ASSUMPTION of the scenario). The controller never knows whether an emulator or a real
//! drive takes the command.

use arm_model::Vec2;
use ipc_types::CommandMode;
use scenarios::ActuatorConfig;

/// One actuation in command-frame form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// How the plant reads `motor`/`tau`.
    pub mode: CommandMode,
    /// Joint torques (N m).
    pub tau: [f64; 2],
    /// Motor values (A for currents).
    pub motor: [f64; 4],
}

/// Turns joint torques into the rig's command.
#[derive(Debug, Clone, PartialEq)]
pub struct Actuator {
    config: ActuatorConfig,
}

impl Actuator {
    /// The interface a scenario names.
    pub fn new(config: &ActuatorConfig) -> Self {
        Self {
            config: config.clone(),
        }
    }

    /// The command for joint torques `tau` (N m).
    pub fn command(&self, tau: Vec2) -> Actuation {
        match self.config {
            ActuatorConfig::JointTorque => Actuation {
                mode: CommandMode::JointTorque,
                tau: [tau[0], tau[1]],
                motor: [0.0; 4],
            },
            ActuatorConfig::MotorCurrent {
                torque_constant,
                gear_ratio,
            } => {
                // 002 eq. (4.11): tau_motor = K_tn I_ref; the joint sees N tau_motor.
                let k = 1.0 / (gear_ratio * torque_constant);
                Actuation {
                    mode: CommandMode::MotorCurrent,
                    tau: [tau[0], tau[1]],
                    motor: [tau[0] * k, tau[1] * k, 0.0, 0.0],
                }
            }
        }
    }

    /// "joint_torque" or "motor_current(K_tn, N)".
    pub fn describe(&self) -> String {
        match self.config {
            ActuatorConfig::JointTorque => "joint_torque".to_string(),
            ActuatorConfig::MotorCurrent {
                torque_constant,
                gear_ratio,
            } => format!("motor_current(K_tn = {torque_constant} N m/A, N = {gear_ratio})"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn currents_are_the_torque_over_gear_ratio_times_torque_constant() {
        let a = Actuator::new(&ActuatorConfig::MotorCurrent {
            torque_constant: 0.01595,
            gear_ratio: 60.0,
        });
        let c = a.command(Vec2::new(0.957, -0.4785));
        assert_eq!(c.mode, CommandMode::MotorCurrent);
        assert!((c.motor[0] - 1.0).abs() < 1e-12 && (c.motor[1] + 0.5).abs() < 1e-12);
    }
}
