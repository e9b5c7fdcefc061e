//! 002 Method 1: inverse kinematics + independent joint PD with acceleration feed-forward.

use crate::laws::{LawError, LawInput, LawOutput};
use arm_model::{Arm, Elbow, Vec2};

/// u = K_p (q_ref − q) + K_d (q_ref' − q') + q_ref''  (002 eqs. (3.1)-(3.4)), per joint, on
/// q_ref = IK(x_ref) (002 eq. (4.2), corrected per errata 002-1: atan2, l2 sin th2).
///
/// ASSUMPTION (SEEDS-SPEC §3.2: the u-to-current conversion is not reported): the acceleration
/// command u becomes torque through the controller's nominal arm model,
/// tau = M(q) u + C(q, q') q' + G(q), or, with `nominal_inertia` set, joint by joint as the
/// paper's Method 1 does ("M, V and g are not inserted in the control"): tau_n = J_n u_n.
#[derive(Debug, Clone)]
pub struct Method1 {
    arm: Arm,
    /// K_p (1/s^2).
    pub kp: f64,
    /// K_d (1/s).
    pub kd: f64,
    /// IK branch.
    pub elbow: Elbow,
    /// Independent joints with these constant inertias (kg m^2); `None`: the full model.
    pub nominal_inertia: Option<Vec2>,
}

impl Method1 {
    /// Method 1 on the nominal `arm` with gains `kp`, `kd`.
    pub fn new(arm: Arm, kp: f64, kd: f64, elbow: Elbow) -> Self {
        Self {
            arm,
            kp,
            kd,
            elbow,
            nominal_inertia: None,
        }
    }

    /// One step.
    pub fn step(&mut self, input: &LawInput, _dt: f64) -> Result<LawOutput, LawError> {
        let r = input.reference.joint(&self.arm, self.elbow)?;
        // 002 eq. (3.4): PD on the joint error plus acceleration feed-forward.
        let u = self.kp * (r.q - input.q) + self.kd * (r.dq - input.dq) + r.ddq;
        let tau = match self.nominal_inertia {
            Some(j) => j.component_mul(&u),
            None => {
                self.arm.mass_matrix(input.q) * u
                    + self.arm.coriolis(input.q, input.dq)
                    + self.arm.gravity(input.q)
            }
        };
        Ok(LawOutput { tau, q_ref: r.q })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{CartesianRef, Reference};
    use arm_model::ArmParams;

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
                    t_s: 0.0,
                    q,
                    dq: Vec2::zeros(),
                    reference: Reference::Cartesian(CartesianRef {
                        p,
                        v: Vec2::zeros(),
                        a: Vec2::zeros(),
                    }),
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
                    t_s: 0.0,
                    q,
                    dq: Vec2::zeros(),
                    reference: Reference::Cartesian(CartesianRef {
                        p,
                        v: Vec2::zeros(),
                        a: Vec2::zeros(),
                    }),
                },
                1e-3,
            )
            .unwrap();
        // The commanded acceleration M^-1 tau has the sign of the error on joint 1.
        let acc = arm.mass_matrix(q).try_inverse().unwrap() * out.tau;
        assert!(
            (acc[0] - 60.0).abs() < 1e-6 && acc[1].abs() < 1e-6,
            "{acc:?}"
        );
    }
}
