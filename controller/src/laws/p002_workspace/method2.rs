//! 002 Method 2, Direct Cartesian: a Cartesian PD acceleration command turned into joint
//! torques through the Cartesian mass matrix, as printed or in the exact operational-space form.

use crate::laws::{LawError, LawInput, LawOutput};
use crate::trajectory::CartesianRef;
use arm_model::{Arm, Vec2};
use super::config::CartesianForm;

/// a = K_p (x_ref − x) + K_d (x_ref' − x') + x_ref''  (002 eq. (4.6), corrected per 002-4:
/// acceleration feed-forward), x = FK(q) (4.12), x' = J q' (4.13).
#[derive(Debug, Clone)]
pub struct Method2 {
    arm: Arm,
    /// K_p (1/s^2).
    pub kp: f64,
    /// K_d (1/s).
    pub kd: f64,
    /// Printed or exact.
    pub form: CartesianForm,
    /// Reflected rotor inertia added to the nominal M(q) diagonal (kg m^2).
    pub rotor_inertia: Vec2,
}

/// The Direct Cartesian force command and any joint-space extra torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianCommand {
    /// F_ref before any observer (N).
    pub force: Vec2,
    /// Torque added after J^T F (the exact form's C(q, q') q' + G(q)), N m.
    pub tau_extra: Vec2,
    /// J(q).
    pub jacobian: arm_model::Mat2,
    /// M_x(q) (kg).
    pub mx: arm_model::Mat2,
    /// x' = J q' (m/s).
    pub tip_velocity: Vec2,
}

impl Method2 {
    /// Method 2 on the nominal `arm`.
    pub fn new(arm: Arm, kp: f64, kd: f64, form: CartesianForm) -> Self {
        Self {
            arm,
            kp,
            kd,
            form,
            rotor_inertia: Vec2::zeros(),
        }
    }

    /// The nominal arm.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The force command of eqs. (4.6)-(4.9) for the tip reference `r`.
    pub fn command(
        &self,
        q: Vec2,
        dq: Vec2,
        r: &CartesianRef,
    ) -> Result<CartesianCommand, LawError> {
        let arm = &self.arm;
        let x = arm.forward(q);
        let jacobian = arm.jacobian(q);
        let tip_velocity = jacobian * dq;
        // 002 eq. (4.6), corrected per 002-4.
        let a = self.kp * (r.p - x) + self.kd * (r.v - tip_velocity) + r.a;
        // 002 eq. (4.9): M_x = J^-T M J^-1 (undefined at q2 = 0, pi: errata 002-16), with M the
        // nominal links plus the reflected rotor inertia, if the scenario gives one.
        if q[1].sin().abs() < arm_model::SINGULAR_SIN_Q2 {
            return Err(LawError::Singular { q2: q[1] });
        }
        let j_inv = jacobian
            .try_inverse()
            .ok_or(LawError::Singular { q2: q[1] })?;
        let m = arm.mass_matrix(q) + arm_model::Mat2::from_diagonal(&self.rotor_inertia);
        let mx_raw = j_inv.transpose() * m * j_inv;
        let mx = (mx_raw + mx_raw.transpose()) * 0.5;
        let (force, tau_extra) = match self.form {
            // 002 eqs. (4.7), (4.8), (4.14), (4.15), corrected per 002-5 (M_x, not M_theta).
            CartesianForm::Printed => (mx * a, Vec2::zeros()),
            // Exact operational-space law: tau = J^T M_x (a − J' q') + C q' + G (SEEDS-SPEC §3.2).
            CartesianForm::Exact => (
                mx * (a - arm.jacobian_dot(q, dq) * dq),
                // (the rotor inertia adds no velocity terms: diagonal and constant)
                arm.coriolis(q, dq) + arm.gravity(q),
            ),
        };
        Ok(CartesianCommand {
            force,
            tau_extra,
            jacobian,
            mx,
            tip_velocity,
        })
    }

    /// One step: tau = J^T F_ref (+ the exact form's extra torque).
    pub fn step(&mut self, input: &LawInput, _dt: f64) -> Result<LawOutput, LawError> {
        let r = input.reference.cartesian(&self.arm);
        let c = self.command(input.q, input.dq, &r)?;
        Ok(LawOutput {
            tau: c.jacobian.transpose() * c.force + c.tau_extra,
            q_ref: crate::laws::tracking::q_ref_for_telemetry(&self.arm, &input.reference, input.q),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::Reference;
    use arm_model::ArmParams;

    fn arm() -> Arm {
        Arm::new(
            &ArmParams::from_toml_str(scenarios::builtin_arm("microbox").unwrap(), "microbox")
                .unwrap(),
        )
    }

    fn input(q: Vec2, dq: Vec2, r: CartesianRef) -> LawInput {
        LawInput {
            t_s: 0.0,
            q,
            dq,
            reference: Reference::Cartesian(r),
        }
    }

    #[test]
    fn the_commanded_tip_acceleration_is_the_pd_command() {
        let arm = arm();
        let q = Vec2::new(0.2, 1.0);
        let p = arm.forward(q) + Vec2::new(1e-3, -2e-3);
        let r = CartesianRef {
            p,
            v: Vec2::zeros(),
            a: Vec2::new(0.5, 0.1),
        };
        let mut law = Method2::new(arm.clone(), 6000.0, 10.0, CartesianForm::Printed);
        let tau = law.step(&input(q, Vec2::zeros(), r), 1e-3).unwrap().tau;
        // At rest: x'' = J M^-1 tau must equal a = K_p e + x_ref''.
        let acc = arm.jacobian(q)
            * arm.forward_dynamics(q, Vec2::zeros(), tau + arm.damping(Vec2::zeros()));
        let want = 6000.0 * Vec2::new(1e-3, -2e-3) + Vec2::new(0.5, 0.1);
        assert!((acc - want).norm() < 1e-9, "{acc:?} vs {want:?}");
    }

    #[test]
    fn exact_form_cancels_the_velocity_terms_the_printed_form_keeps() {
        let arm = arm();
        let q = Vec2::new(0.2, 1.0);
        let dq = Vec2::new(2.0, -3.0);
        let x = arm.forward(q);
        let v = arm.tip_velocity(q, dq);
        let r = CartesianRef {
            p: x,
            v,
            a: Vec2::zeros(),
        };
        let mut exact = Method2::new(arm.clone(), 6000.0, 10.0, CartesianForm::Exact);
        let tau = exact.step(&input(q, dq, r), 1e-3).unwrap().tau;
        // On the reference with x_ref'' = 0, the exact law gives x'' = 0 (damping aside).
        let ddq = arm.forward_dynamics(q, dq, tau + arm.damping(dq));
        let xdd = arm.jacobian(q) * ddq + arm.jacobian_dot(q, dq) * dq;
        assert!(xdd.norm() < 1e-9, "{xdd:?}");
        let mut printed = Method2::new(arm.clone(), 6000.0, 10.0, CartesianForm::Printed);
        let tau_p = printed.step(&input(q, dq, r), 1e-3).unwrap().tau;
        let ddq_p = arm.forward_dynamics(q, dq, tau_p + arm.damping(dq));
        let xdd_p = arm.jacobian(q) * ddq_p + arm.jacobian_dot(q, dq) * dq;
        assert!(xdd_p.norm() > 0.1, "{xdd_p:?}");
    }

    #[test]
    fn the_stretched_pose_is_refused() {
        let arm = arm();
        let r = CartesianRef {
            p: Vec2::new(0.24, 0.0),
            v: Vec2::zeros(),
            a: Vec2::zeros(),
        };
        let mut law = Method2::new(arm, 6000.0, 10.0, CartesianForm::Printed);
        assert!(matches!(
            law.step(&input(Vec2::zeros(), Vec2::zeros(), r), 1e-3),
            Err(LawError::Singular { .. })
        ));
    }
}
