//! 002 Method 1: inverse kinematics + independent joint PD with acceleration feed-forward.

use super::{LawError, LawInput, LawOutput};
use crate::joint_reference::joint_reference;
use arm_model::{Arm, Elbow};

/// u = K_p (q_ref − q) + K_d (q_ref' − q') + q_ref''  (002 eqs. (3.1)-(3.4)), per joint, on
/// q_ref = IK(x_ref) (002 eq. (4.2), corrected per errata 002-1: atan2, l2 sin th2).
///
/// ASSUMPTION (SEEDS-SPEC §3.2: the u-to-current conversion is not reported): the acceleration
/// command u becomes torque through the controller's nominal arm model,
/// tau = M(q) u + C(q, q') q' + G(q).
#[derive(Debug, Clone)]
pub struct Method1 {
    arm: Arm,
    /// K_p (1/s^2).
    pub kp: f64,
    /// K_d (1/s).
    pub kd: f64,
    /// IK branch.
    pub elbow: Elbow,
}

impl Method1 {
    /// Method 1 on the nominal `arm` with gains `kp`, `kd`.
    pub fn new(arm: Arm, kp: f64, kd: f64, elbow: Elbow) -> Self {
        Self { arm, kp, kd, elbow }
    }

    /// One step.
    pub fn step(&mut self, input: &LawInput, _dt: f64) -> Result<LawOutput, LawError> {
        let r = joint_reference(&self.arm, &input.reference, self.elbow)?;
        // 002 eq. (3.4): PD on the joint error plus acceleration feed-forward.
        let u = self.kp * (r.q - input.q) + self.kd * (r.dq - input.dq) + r.ddq;
        let tau = self.arm.mass_matrix(input.q) * u
            + self.arm.coriolis(input.q, input.dq)
            + self.arm.gravity(input.q);
        Ok(LawOutput { tau, q_ref: r.q })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::CartesianRef;
    use arm_model::{ArmParams, Vec2};

    fn arm() -> Arm {
        Arm::new(
            &ArmParams::from_toml_str(scenarios::builtin_arm("microbox").unwrap(), "microbox")
                .unwrap(),
        )
    }

    #[test]
    fn on_the_reference_it_commands_the_feed_forward_torque_only() {
        let arm = arm();
        let q = Vec2::new(0.3, 0.9);
        let p = arm.forward(q);
        let mut law = Method1::new(arm.clone(), 6000.0, 154.9, Elbow::Positive);
        let out = law
            .step(
                &LawInput {
                    q,
                    dq: Vec2::zeros(),
                    reference: CartesianRef {
                        p,
                        v: Vec2::zeros(),
                        a: Vec2::zeros(),
                    },
                },
                1e-3,
            )
            .unwrap();
        assert!((out.q_ref - q).norm() < 1e-12);
        assert!(out.tau.norm() < 1e-9, "{:?}", out.tau);
    }

    #[test]
    fn a_joint_error_pulls_toward_the_reference() {
        let arm = arm();
        let q_ref = Vec2::new(0.3, 0.9);
        let p = arm.forward(q_ref);
        let mut law = Method1::new(arm.clone(), 6000.0, 154.9, Elbow::Positive);
        let q = q_ref - Vec2::new(0.01, 0.0);
        let out = law
            .step(
                &LawInput {
                    q,
                    dq: Vec2::zeros(),
                    reference: CartesianRef {
                        p,
                        v: Vec2::zeros(),
                        a: Vec2::zeros(),
                    },
                },
                1e-3,
            )
            .unwrap();
        // The commanded acceleration M^-1 tau has the sign of the error on joint 1.
        let acc = arm.mass_matrix(q).try_inverse().unwrap() * out.tau;
        assert!((acc[0] - 60.0).abs() < 1e-6 && acc[1].abs() < 1e-6, "{acc:?}");
    }
}
