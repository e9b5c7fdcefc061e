//! From a Cartesian reference to joint references: q_ref = IK(p), q_ref' = J^-1 v,
//! q_ref'' = J^-1 (a − J' q_ref') (SEEDS-SPEC §0.3 and §2.3's feed-forward).

use crate::trajectory::CartesianRef;
use arm_model::{Arm, Elbow, IkError, Vec2};

/// Joint references (rad, rad/s, rad/s^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointRef {
    pub q: Vec2,
    pub dq: Vec2,
    pub ddq: Vec2,
}

/// The joint references on branch `elbow` for Cartesian reference `r`.
pub fn joint_reference(arm: &Arm, r: &CartesianRef, elbow: Elbow) -> Result<JointRef, IkError> {
    let q = arm.inverse(r.p, elbow)?;
    let j = arm.jacobian(q);
    // Away from q2 = 0, pi the Jacobian is invertible; at the singular start of the step tests
    // (errata 002-16) the reference is at rest, so zero rates are the right answer there.
    let Some(j_inv) = j.try_inverse().filter(|_| j.determinant().abs() > 1e-9) else {
        return Ok(JointRef {
            q,
            dq: Vec2::zeros(),
            ddq: Vec2::zeros(),
        });
    };
    let dq = j_inv * r.v;
    let ddq = j_inv * (r.a - arm.jacobian_dot(q, dq) * dq);
    Ok(JointRef { q, dq, ddq })
}
