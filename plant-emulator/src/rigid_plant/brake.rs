//! The rigid arm's holding brakes as physics: a friction-like torque per joint, up to its
//! holding limit, that the arm's dynamics integrate against, and the plant truth of motion
//! while it is engaged (`moved_while_braked_rad`), measured from the integrated state.
//!
//! Each sub-step the brake first asks what torque would bring every joint to rest within the
//! step (M(q) (-q'/h) + C q' + G + D q'). A joint whose share of it is within its holding
//! limit sticks: its velocity is exactly 0 and its angle does not change, so a brake that
//! holds shows exactly no motion. A joint whose share exceeds it slips, braked by its holding
//! limit (kinetic = static, ASSUMPTION: a dry-friction brake with one coefficient) and
//! integrated with semi-implicit Euler at the sub-step (a stopping or slipping joint is not
//! what the offline comparisons measure). With one joint stuck and one slipping, the stuck
//! joint's torque is solved again with the slipping one's saturated.
//!
//! While braked the drive applies nothing, and friction, disturbance and motor inertia are
//! not integrated (ASSUMPTION: the brake's torque dominates them; the stopping distance it
//! gives is a lower bound for a geared arm whose rotors also have to stop).

use arm_model::{Arm, ArmState, Vec2};

/// A joint still moving this long after its brake engaged is slipping, not stopping (s): from
/// then on its travel counts as motion while braked. ASSUMPTION: a holding brake rated at its
/// drive's torque stops these arms from their velocity limits within milliseconds (the
/// Micro-Box arm, 0.0068 kg m^2 at 12.6 rad/s under 100 N m: about 1 us; Suresh's, about
/// 0.2 kg m^2 at 5 rad/s: about 10 ms), so 0.1 s leaves an order of magnitude of margin.
pub const BRAKE_SETTLE_S: f64 = 0.1;

/// A holding brake per joint, and what it let through.
#[derive(Debug, Clone)]
pub struct HoldingBrake {
    /// Holding torque per joint (N m); infinite: an ideal brake that stops in one sub-step.
    holding_nm: [f64; 2],
    /// Where each joint came to rest under the engaged brake (None: not at rest yet), or
    /// where it was [`BRAKE_SETTLE_S`] after the brake engaged if it never did.
    rest: [Option<f64>; 2],
    /// Time since the brake engaged (s).
    engaged_s: f64,
    /// Largest displacement from a rest point while engaged (rad).
    moved: f64,
}

impl HoldingBrake {
    /// A brake holding up to `holding_nm` per joint (N m).
    pub fn new(holding_nm: [f64; 2]) -> Self {
        Self {
            holding_nm,
            rest: [None; 2],
            engaged_s: 0.0,
            moved: 0.0,
        }
    }

    /// An ideal brake: any torque is held, every joint stops within one sub-step.
    pub fn ideal() -> Self {
        Self::new([f64::INFINITY; 2])
    }

    /// The holding torque per joint (N m).
    pub fn holding_nm(&self) -> [f64; 2] {
        self.holding_nm
    }

    /// Sets the holding torque (a worn or failing brake in a test; a real one is fixed).
    pub fn set_holding_nm(&mut self, holding_nm: [f64; 2]) {
        self.holding_nm = holding_nm;
    }

    /// The brake was released by a command: the next engagement starts a new measure.
    pub fn released(&mut self) {
        self.rest = [None; 2];
        self.engaged_s = 0.0;
    }

    /// Largest joint displacement (rad) from where each joint was at rest under the engaged
    /// brake (or [`BRAKE_SETTLE_S`] after it engaged): 0 for a brake that holds, whatever the
    /// load; the travel of a joint stopping normally does not count.
    pub fn moved_rad(&self) -> f64 {
        self.moved
    }

    /// One sub-step `h` (s) of the arm under the engaged brake.
    pub fn step(&mut self, arm: &Arm, s: ArmState, h: f64) -> ArmState {
        let (q, dq) = (s.q, s.dq);
        for j in 0..2 {
            if self.rest[j].is_none() && (dq[j] == 0.0 || self.engaged_s >= BRAKE_SETTLE_S) {
                self.rest[j] = Some(q[j]);
            }
        }
        self.engaged_s += h;
        let m = arm.mass_matrix(q);
        let bias = arm.coriolis(q, dq) + arm.gravity(q) + arm.damping(dq);
        let stop_a = -dq / h;
        // Torque that would stop both joints within this sub-step.
        let need = m * stop_a + bias;
        let holds = |j: usize, t: f64| t.abs() <= self.holding_nm[j];
        let sat = |j: usize, t: f64| t.clamp(-self.holding_nm[j], self.holding_nm[j]);
        // One joint `j` slips at its limit: can the other, `k`, still be held at rest?
        let one_slips = |j: usize, k: usize| {
            let tau_j = sat(j, need[j]);
            let a_k = stop_a[k];
            let a_j = (tau_j - bias[j] - m[(j, k)] * a_k) / m[(j, j)];
            let tau_k = m[(k, j)] * a_j + m[(k, k)] * a_k + bias[k];
            let mut a = Vec2::zeros();
            a[j] = a_j;
            a[k] = a_k;
            holds(k, tau_k).then_some(a)
        };
        let (a, stuck) = match (holds(0, need[0]), holds(1, need[1])) {
            (true, true) => (stop_a, [true, true]),
            (h0, h1) => {
                // Try the failing joint(s) as the one that slips; both slip if neither works.
                // (Stopping one joint at once may need more torque from the other than it
                // holds, though it holds when the first only decelerates at its own limit.)
                let first = if h0 {
                    None
                } else {
                    one_slips(0, 1).map(|a| (a, [false, true]))
                };
                let second = if h1 {
                    None
                } else {
                    one_slips(1, 0).map(|a| (a, [true, false]))
                };
                first.or(second).unwrap_or_else(|| {
                    let tau = Vec2::new(sat(0, need[0]), sat(1, need[1]));
                    (solve(&m, tau - bias), [false, false])
                })
            }
        };
        let mut next = s;
        for j in 0..2 {
            if stuck[j] {
                next.dq[j] = 0.0;
                // An angle held by the brake does not change, not even by rounding.
                next.q[j] = q[j];
                if self.rest[j].is_none() {
                    self.rest[j] = Some(q[j]);
                }
            } else {
                next.dq[j] = dq[j] + a[j] * h;
                next.q[j] = q[j] + next.dq[j] * h;
                // It came to rest within the step and moves again (the other way).
                if self.rest[j].is_none() && next.dq[j] * dq[j] < 0.0 {
                    self.rest[j] = Some(q[j]);
                }
            }
            if let Some(r) = self.rest[j] {
                self.moved = self.moved.max((next.q[j] - r).abs());
            }
        }
        next
    }
}

/// `m^-1 rhs` for the 2x2 symmetric positive definite mass matrix (Cramer's rule).
fn solve(m: &arm_model::Mat2, rhs: Vec2) -> Vec2 {
    let (m11, m12, m22) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
    let det = m11 * m22 - m12 * m12;
    Vec2::new(
        (m22 * rhs[0] - m12 * rhs[1]) / det,
        (m11 * rhs[1] - m12 * rhs[0]) / det,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rigid_arm::RigidArm;

    const DT: f64 = 1e-3;

    /// Suresh's arm (001: gravity 9.8 m/s^2), both links horizontal, braked, `holding` N m.
    fn suresh_braked(holding: f64) -> RigidArm {
        let params = arm_model::ArmParams::from_toml_str(
            scenarios::builtin_arm("suresh").unwrap(),
            "suresh",
        )
        .unwrap();
        let mut arm = RigidArm::new(&params, [0.0, 0.0], [0.0, 0.0], 10)
            .with_brake(HoldingBrake::new([holding; 2]));
        arm.brake();
        arm
    }

    #[test]
    fn f14_a_brake_that_holds_shows_no_motion_and_one_released_wrongly_does() {
        let mut arm = suresh_braked(100.0);
        for _ in 0..500 {
            arm.step(DT);
        }
        assert_eq!(arm.moved_while_braked_rad(), 0.0);
        assert_eq!(arm.state().q, Vec2::zeros());
        // The brake lets go while the drive still holds it braked (no command released it).
        arm.holding_brake_mut().set_holding_nm([0.0; 2]);
        for _ in 0..200 {
            arm.step(DT);
        }
        assert!(arm.braked(), "nothing but the brake itself changed");
        let moved = arm.moved_while_braked_rad();
        assert!(
            moved > 0.05,
            "a brake that let go under gravity reported {moved} rad"
        );
    }

    #[test]
    fn a_moving_joint_decelerates_under_the_holding_torque_and_then_holds() {
        // Horizontal arm (no gravity), joint 1 turning at 2 rad/s under a weak brake, joint 2
        // at rest under one strong enough for the reaction of joint 1's deceleration: joint 1
        // stops over a finite distance, then both stay.
        let params = arm_model::ArmParams::from_toml_str(
            scenarios::builtin_arm("microbox").unwrap(),
            "microbox",
        )
        .unwrap();
        let mut arm = RigidArm::new(&params, [0.0, 0.5], [2.0, 0.0], 10)
            .with_brake(HoldingBrake::new([0.5, 5.0]));
        arm.brake();
        arm.step(DT);
        assert!(
            arm.state().dq[0] > 0.0,
            "a finite brake does not stop at once"
        );
        for _ in 0..2000 {
            arm.step(DT);
        }
        assert_eq!(arm.state().dq, Vec2::zeros(), "stopped");
        let stopped_at = arm.state().q;
        assert!(stopped_at[0] > 0.0);
        for _ in 0..100 {
            arm.step(DT);
        }
        assert_eq!(arm.state().q, stopped_at, "and held");
        assert_eq!(
            arm.moved_while_braked_rad(),
            0.0,
            "the stopping travel is not motion while held"
        );
    }

    #[test]
    fn an_ideal_brake_stops_within_one_sub_step() {
        let mut arm = suresh_braked(f64::INFINITY);
        arm.set_torque(Vec2::zeros());
        for _ in 0..20 {
            arm.step(DT);
        }
        assert!(arm.state().dq.norm() > 0.0, "released, the arm falls");
        arm.brake();
        arm.step(DT);
        assert_eq!(arm.state().dq, Vec2::zeros());
    }
}
