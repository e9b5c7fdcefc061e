//! 001 eq. (13): computed-torque PID on the controller's nominal model,
//! tau = M(q) (q_d'' + k_v e' + k_p e + k_i ∫e dt) + N(q, q') [+ tau_d], e = q_d − q,
//! so that e''' + k_v e'' + k_p e' + k_i e = 0 on an exact model (errata 001-13, 001-14).
//! The disturbance tau_d is in the law only when the scenario says the law knows it (the
//! paper's printed eq. (13)); otherwise it acts in the plant alone.

use super::nominal::n_vector;
use crate::laws::{LawError, LawInput, LawOutput};
use arm_model::{Arm, Disturbance, Elbow, Vec2};

/// Computed-torque PID.
#[derive(Debug, Clone)]
pub struct CtPid {
    arm: Arm,
    /// k_p (1/s^2), k_v (1/s), k_i (1/s^3).
    pub kp: f64,
    pub kv: f64,
    pub ki: f64,
    /// IK branch for Cartesian references.
    pub elbow: Elbow,
    viscous: Vec2,
    disturbance: Option<Disturbance>,
    integral: Vec2,
}

impl CtPid {
    /// The law on the nominal `arm` with F(q') = `viscous` q' and, if given, a known tau_d
    /// (001 eq. (7), the same model the plant feels).
    pub fn new(
        arm: Arm,
        kp: f64,
        kv: f64,
        ki: f64,
        elbow: Elbow,
        viscous: Vec2,
        disturbance: Option<Disturbance>,
    ) -> Self {
        Self {
            arm,
            kp,
            kv,
            ki,
            elbow,
            viscous,
            disturbance,
            integral: Vec2::zeros(),
        }
    }

    /// True if the law cancels a known tau_d (eq. (13) as printed).
    pub fn cancels_disturbance(&self) -> bool {
        self.disturbance.is_some()
    }

    /// ∫e dt so far (rad s).
    pub fn integral(&self) -> Vec2 {
        self.integral
    }

    /// One step of length `dt`.
    pub fn step(&mut self, input: &LawInput, dt: f64) -> Result<LawOutput, LawError> {
        let r = input.reference.joint(&self.arm, self.elbow)?;
        let (q, dq) = (input.q, input.dq);
        let e = r.q - q;
        let de = r.dq - dq;
        self.integral += e * dt;
        // 001 eq. (13).
        let v = r.ddq + self.kv * de + self.kp * e + self.ki * self.integral;
        let mut tau = self.arm.mass_matrix(q) * v + n_vector(&self.arm, q, dq, self.viscous);
        if let Some(d) = &self.disturbance {
            tau += d.torque(input.t_s, dq);
        }
        Ok(LawOutput { tau, q_ref: r.q })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joint_reference::JointRef;
    use crate::trajectory::Reference;
    use arm_model::ArmParams;

    #[test]
    fn on_an_exact_model_the_error_obeys_the_third_order_law() {
        let arm = Arm::new(
            &ArmParams::from_toml_str(scenarios::builtin_arm("suresh").unwrap(), "suresh").unwrap(),
        );
        let mut law = CtPid::new(
            arm.clone(),
            300.0,
            30.0,
            1000.0,
            Elbow::Positive,
            Vec2::zeros(),
            None,
        );
        let mut s = arm_model::ArmState {
            q: Vec2::new(-1.0, 0.3),
            dq: Vec2::zeros(),
        };
        let target = Vec2::new(-1.2, 0.6);
        let dt = 1e-3;
        for k in 0..3000 {
            let input = LawInput {
                t_s: k as f64 * dt,
                q: s.q,
                dq: s.dq,
                reference: Reference::Joint(JointRef {
                    q: target,
                    dq: Vec2::zeros(),
                    ddq: Vec2::zeros(),
                }),
            };
            let tau = law.step(&input, dt).unwrap().tau;
            s = arm.integrate(s, tau, dt, 4);
        }
        // Poles at (s + 10)^3: after 3 s the error is down by far more than 1e-3.
        assert!((s.q - target).norm() < 1e-4, "{:?}", s.q - target);
    }
}
