//! The predefined path P(s) of 000 §1.2 (c): a circle parameterised by arc length s (m) from
//! its start point in its sense of travel, its joint-space image on one IK branch, and the
//! joint reversal points s* where a joint's motion changes sign (dq_n/ds = 0), which the law
//! treats specially (SEEDS-SPEC §1.2 (a)).

use arm_model::{Arm, Elbow, IkError, Mat2, Vec2};
use scenarios::GuidedCircleConfig;
use std::f64::consts::TAU;

/// Room for joint reversal points on one lap (a circle has four for a 2R arm).
pub const MAX_REVERSALS: usize = 16;

/// The joint image of the path at one s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathJoint {
    /// q(s) (rad).
    pub q: Vec2,
    /// dq/ds = J^-1 P'(s) (rad/m).
    pub dq_ds: Vec2,
    /// The Jacobian at q(s).
    pub jacobian: Mat2,
}

/// The guided circle.
#[derive(Debug, Clone, PartialEq)]
pub struct GuidedCircle {
    arm: Arm,
    center: Vec2,
    radius: f64,
    start_angle: f64,
    sense: f64,
    elbow: Elbow,
    reversals: [f64; MAX_REVERSALS],
    reversal_joint: [u8; MAX_REVERSALS],
    n_reversals: usize,
}

impl GuidedCircle {
    /// The path of a `guided_circle` trajectory on `arm`, IK branch `elbow`. Fails if a point of
    /// it is out of reach or singular.
    pub fn new(c: &GuidedCircleConfig, arm: &Arm, elbow: Elbow) -> Result<Self, IkError> {
        let mut p = Self {
            arm: arm.clone(),
            center: Vec2::new(c.center[0], c.center[1]),
            radius: c.radius,
            start_angle: c.start_angle,
            sense: if c.counter_clockwise { 1.0 } else { -1.0 },
            elbow,
            reversals: [0.0; MAX_REVERSALS],
            reversal_joint: [0; MAX_REVERSALS],
            n_reversals: 0,
        };
        p.find_reversals()?;
        Ok(p)
    }

    /// One lap's length 2 pi rho (m).
    pub fn lap_length(&self) -> f64 {
        TAU * self.radius
    }

    /// The centre (m).
    pub fn center(&self) -> Vec2 {
        self.center
    }

    /// The radius (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    fn angle(&self, s: f64) -> f64 {
        self.start_angle + self.sense * s / self.radius
    }

    /// P(s) (m).
    pub fn point(&self, s: f64) -> Vec2 {
        let (sa, ca) = self.angle(s).sin_cos();
        self.center + Vec2::new(ca, sa) * self.radius
    }

    /// P'(s): the unit tangent in the sense of travel.
    pub fn tangent(&self, s: f64) -> Vec2 {
        let (sa, ca) = self.angle(s).sin_cos();
        Vec2::new(-sa, ca) * self.sense
    }

    /// P''(s): the curvature vector, toward the centre, 1/rho long.
    pub fn curvature(&self, s: f64) -> Vec2 {
        let (sa, ca) = self.angle(s).sin_cos();
        -Vec2::new(ca, sa) / self.radius
    }

    /// q(s), dq/ds and J at s.
    pub fn joint(&self, s: f64) -> Result<PathJoint, IkError> {
        let q = self.arm.inverse(self.point(s), self.elbow)?;
        let jacobian = self.arm.jacobian(q);
        let dq_ds = jacobian
            .try_inverse()
            .filter(|_| jacobian.determinant().abs() > 1e-9)
            .map(|j_inv| j_inv * self.tangent(s))
            .ok_or(IkError::NonFinite)?;
        Ok(PathJoint { q, dq_ds, jacobian })
    }

    /// The path parameter in [0, lap) of the path point nearest `p` (m).
    pub fn nearest(&self, p: Vec2) -> f64 {
        let r = p - self.center;
        let a = r[1].atan2(r[0]);
        let s = (a - self.start_angle) * self.sense * self.radius;
        s.rem_euclid(self.lap_length())
    }

    fn find_reversals(&mut self) -> Result<(), IkError> {
        const N: usize = 7200;
        let lap = self.lap_length();
        let ds = lap / N as f64;
        let mut prev = self.joint(0.0)?.dq_ds;
        for k in 1..=N {
            let s = k as f64 * ds;
            let now = self.joint(s)?.dq_ds;
            for n in 0..2 {
                if prev[n] * now[n] < 0.0 && self.n_reversals < MAX_REVERSALS {
                    let (mut a, mut b) = (s - ds, s);
                    for _ in 0..80 {
                        let m = 0.5 * (a + b);
                        if self.joint(m)?.dq_ds[n] * prev[n] > 0.0 {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    self.reversals[self.n_reversals] = b.min(lap);
                    self.reversal_joint[self.n_reversals] = n as u8;
                    self.n_reversals += 1;
                }
            }
            prev = now;
        }
        Ok(())
    }

    /// The joint reversal points of one lap: (s*, joint index), in order of s.
    pub fn reversals(&self) -> impl Iterator<Item = (f64, usize)> + '_ {
        (0..self.n_reversals).map(|k| (self.reversals[k], usize::from(self.reversal_joint[k])))
    }

    /// The first reversal point strictly after `s` (laps repeat).
    pub fn next_reversal(&self, s: f64) -> f64 {
        let lap = self.lap_length();
        let base = (s / lap).floor() * lap;
        let mut best = f64::INFINITY;
        for k in 0..self.n_reversals {
            for laps in [0.0, 1.0] {
                let r = base + laps * lap + self.reversals[k];
                if r > s + 1e-12 && r < best {
                    best = r;
                }
            }
        }
        best
    }

    /// The sign of each joint's motion as the path leaves s (+1, -1, or 0 for a joint that
    /// does not move): evaluated a hair past s, so that at a reversal point it is the sign of
    /// the motion to come.
    pub fn direction(&self, s: f64) -> Result<[f64; 2], IkError> {
        let d = self.joint(s + 1e-9)?.dq_ds;
        let sign = |v: f64| {
            if v.abs() < 1e-12 {
                0.0
            } else {
                v.signum()
            }
        };
        Ok([sign(d[0]), sign(d[1])])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arm_model::ArmParams;

    pub(crate) fn circle() -> GuidedCircle {
        let arm = Arm::new(
            &ArmParams::from_toml_str(scenarios::builtin_arm("reedman").unwrap(), "reedman")
                .unwrap(),
        );
        GuidedCircle::new(
            &GuidedCircleConfig {
                center: [0.60, 0.15],
                radius: 0.025,
                start_angle: 20f64.to_radians(),
                counter_clockwise: true,
            },
            &arm,
            Elbow::Positive,
        )
        .unwrap()
    }

    #[test]
    fn the_path_is_the_50_mm_circle_by_arc_length() {
        let c = circle();
        assert!((c.lap_length() - 0.05 * std::f64::consts::PI).abs() < 1e-15);
        let p0 = c.point(0.0);
        assert!(((p0 - c.center()).norm() - 0.025).abs() < 1e-15);
        let h = 1e-6;
        let fd = (c.point(0.01 + h) - c.point(0.01 - h)) / (2.0 * h);
        assert!((fd - c.tangent(0.01)).norm() < 1e-8);
        let fd2 = (c.tangent(0.01 + h) - c.tangent(0.01 - h)) / (2.0 * h);
        assert!((fd2 - c.curvature(0.01)).norm() < 1e-6);
        assert!((c.nearest(c.point(0.123)) - 0.123).abs() < 1e-12);
    }

    #[test]
    fn each_joint_reverses_twice_a_lap_where_its_rate_vanishes() {
        let c = circle();
        let r: Vec<(f64, usize)> = c.reversals().collect();
        assert_eq!(r.len(), 4, "{r:?}");
        assert_eq!(r.iter().filter(|(_, n)| *n == 0).count(), 2);
        for (s, n) in r {
            assert!(c.joint(s).unwrap().dq_ds[n].abs() < 1e-9);
            let before = c.direction(s - 1e-4).unwrap()[n];
            let after = c.direction(s).unwrap()[n];
            assert_eq!(before, -after, "joint {n} at s = {s}");
        }
        // Joint 1 reverses about 40.6 deg of arc after the 20 deg start (at 60.6 deg).
        let first = c.next_reversal(0.0);
        assert!(
            (first / 0.025 - 40.6f64.to_radians()).abs() < 0.01,
            "{first}"
        );
        assert!(c.next_reversal(c.lap_length() + 1e-3) > c.lap_length());
    }
}
