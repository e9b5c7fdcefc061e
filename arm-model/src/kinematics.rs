//! Kinematics of the 2R arm in frame A: forward and inverse kinematics, Jacobian and its
//! time derivative, tip velocity and reach (SEEDS-SPEC §0.1, §0.3; 002 eqs. (4.10), (4.12), (4.13)).

use std::f64::consts::PI;

use crate::error::IkError;
use crate::{Arm, Mat2, Vec2};

/// Elbow branch of the inverse kinematics: the sign of q2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Elbow {
    /// q2 >= 0 (elbow "up" for a point in the first quadrant).
    Positive,
    /// q2 <= 0.
    Negative,
}

impl Elbow {
    /// The branch a given elbow angle q2 lies on (q2 = 0 counts as `Positive`).
    pub fn of(q2: f64) -> Elbow {
        if q2 >= 0.0 {
            Elbow::Positive
        } else {
            Elbow::Negative
        }
    }
}

/// Slack on |cos q2| <= 1 in the IK, so that points on the reach boundary (e.g. the
/// fully stretched pose (0.24, 0) of 002 §3.3) are not rejected for rounding. In terms of
/// distance it is about l1 l2 / r * 1e-12 m, far below any sensor resolution.
const IK_COS_SLACK: f64 = 1e-12;

impl Arm {
    /// Tip position. SEEDS-SPEC §0.1, 002 eq. (4.12):
    /// x = l1 cos q1 + l2 cos(q1+q2), y = l1 sin q1 + l2 sin(q1+q2).
    pub fn forward(&self, q: Vec2) -> Vec2 {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        Vec2::new(self.l1 * c1 + self.l2 * c12, self.l1 * s1 + self.l2 * s12)
    }

    /// Joint angles that put the tip at `p`, on the chosen elbow branch. SEEDS-SPEC §0.3
    /// (002 eq. (4.2) as corrected by erratum 002-1; four-quadrant atan2):
    /// D = (x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2), q2 = atan2(+/- sqrt(1 - D^2), D),
    /// q1 = atan2(y, x) - atan2(l2 sin q2, l1 + l2 cos q2).
    /// q1 is returned in (-pi, pi]. At the base point of an arm with l1 = l2 any q1 would do;
    /// the formula's value is returned.
    pub fn inverse(&self, p: Vec2, elbow: Elbow) -> Result<Vec2, IkError> {
        let (x, y) = (p[0], p[1]);
        if !(x.is_finite() && y.is_finite()) {
            return Err(IkError::NonFinite);
        }
        let (l1, l2) = (self.l1, self.l2);
        let r2 = x * x + y * y;
        let d = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if d.abs() > 1.0 + IK_COS_SLACK {
            let (r_min, r_max) = self.reach();
            return Err(IkError::Unreachable {
                x,
                y,
                r: r2.sqrt(),
                r_min,
                r_max,
            });
        }
        let c2 = d.clamp(-1.0, 1.0);
        let s2_abs = (1.0 - c2 * c2).sqrt();
        let s2 = match elbow {
            Elbow::Positive => s2_abs,
            Elbow::Negative => -s2_abs,
        };
        let q2 = s2.atan2(c2);
        let q1 = wrap_pi(y.atan2(x) - (l2 * s2).atan2(l1 + l2 * c2));
        Ok(Vec2::new(q1, q2))
    }

    /// Jacobian d(tip)/dq. SEEDS-SPEC §0.3, 002 eq. (4.13):
    /// J = [[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12]], det J = l1 l2 sin q2.
    pub fn jacobian(&self, q: Vec2) -> Mat2 {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (l1, l2) = (self.l1, self.l2);
        Mat2::new(-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12)
    }

    /// Time derivative of the Jacobian along the motion (q, q'): d/dt of [`Arm::jacobian`].
    pub fn jacobian_dot(&self, q: Vec2, dq: Vec2) -> Mat2 {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (l1, l2) = (self.l1, self.l2);
        let w1 = dq[0];
        let w12 = dq[0] + dq[1];
        Mat2::new(
            -l1 * c1 * w1 - l2 * c12 * w12,
            -l2 * c12 * w12,
            -l1 * s1 * w1 - l2 * s12 * w12,
            -l2 * s12 * w12,
        )
    }

    /// Tip velocity J(q) q'. 002 eq. (4.10).
    pub fn tip_velocity(&self, q: Vec2, dq: Vec2) -> Vec2 {
        self.jacobian(q) * dq
    }

    /// The reach annulus (r_min, r_max) = (|l1 - l2|, l1 + l2), m. SEEDS-SPEC §0.3.
    pub fn reach(&self) -> (f64, f64) {
        ((self.l1 - self.l2).abs(), self.l1 + self.l2)
    }
}

/// Wrap an angle in (-2 pi, 2 pi) (a difference of two atan2 values) into (-pi, pi].
fn wrap_pi(a: f64) -> f64 {
    if a > PI {
        a - 2.0 * PI
    } else if a <= -PI {
        a + 2.0 * PI
    } else {
        a
    }
}
