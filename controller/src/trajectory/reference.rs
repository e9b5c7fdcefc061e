//! What a trajectory yields at one instant: a tip reference (Cartesian) or a joint reference,
//! and the conversions each law needs (IK for joint laws on Cartesian paths, FK for Cartesian
//! laws on joint paths).

use super::CartesianRef;
use crate::joint_reference::{joint_reference, JointRef};
use arm_model::{Arm, Elbow, IkError};

/// The reference at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// Tip position, velocity, acceleration (m, frame A).
    Cartesian(CartesianRef),
    /// Joint angles, rates, accelerations (rad, frame A).
    Joint(JointRef),
}

impl Reference {
    /// The tip reference: as given, or x = FK(q), x' = J q', x'' = J q'' + J' q'.
    pub fn cartesian(&self, arm: &Arm) -> CartesianRef {
        match self {
            Self::Cartesian(c) => *c,
            Self::Joint(j) => {
                let jac = arm.jacobian(j.q);
                CartesianRef {
                    p: arm.forward(j.q),
                    v: jac * j.dq,
                    a: jac * j.ddq + arm.jacobian_dot(j.q, j.dq) * j.dq,
                }
            }
        }
    }

    /// The joint reference: as given, or IK on branch `elbow` with J^-1 feed-forward.
    pub fn joint(&self, arm: &Arm, elbow: Elbow) -> Result<JointRef, IkError> {
        match self {
            Self::Cartesian(c) => joint_reference(arm, c, elbow),
            Self::Joint(j) => Ok(*j),
        }
    }

    /// The tip position only (for telemetry's x_ref).
    pub fn tip(&self, arm: &Arm) -> arm_model::Vec2 {
        match self {
            Self::Cartesian(c) => c.p,
            Self::Joint(j) => arm.forward(j.q),
        }
    }
}
