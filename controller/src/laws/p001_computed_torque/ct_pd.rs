//! 001's computed-torque "simple PD" driven by the Matsuoka oscillator, as reconstructed in
//! errata 001-17: tau = M(q) [k (q_d − q) − b q'] + N(q, q'). It damps q', not e', and has no
//! q_d'' feed-forward (y_out is only piecewise smooth, SEEDS-SPEC §2.2).

use super::nominal::n_vector;
use crate::laws::{LawError, LawInput, LawOutput};
use arm_model::{Arm, Elbow, Vec2};

/// Computed-torque PD.
#[derive(Debug, Clone)]
pub struct CtPd {
    arm: Arm,
    /// k, the stiffness (1/s^2).
    pub k: f64,
    /// b, the damping (1/s).
    pub b: f64,
    /// IK branch for Cartesian references.
    pub elbow: Elbow,
    viscous: Vec2,
}

impl CtPd {
    /// The law on the nominal `arm` with F(q') = `viscous` q'.
    pub fn new(arm: Arm, k: f64, b: f64, elbow: Elbow, viscous: Vec2) -> Self {
        Self {
            arm,
            k,
            b,
            elbow,
            viscous,
        }
    }

    /// One step.
    pub fn step(&mut self, input: &LawInput, _dt: f64) -> Result<LawOutput, LawError> {
        let r = input.reference.joint(&self.arm, self.elbow)?;
        let (q, dq) = (input.q, input.dq);
        // 001, final PD equation, reconstructed per 001-17.
        let u = self.k * (r.q - q) - self.b * dq;
        let tau = self.arm.mass_matrix(q) * u + n_vector(&self.arm, q, dq, self.viscous);
        Ok(LawOutput { tau, q_ref: r.q })
    }
}
