//! Plant truth for the safety claims of 000 Sec. 3 (no motion against the user, no motion
//! without the user), counted per period from the true state, not from what the controller
//! believes. A joint "moves" only when its drive moves: the wheel advances AND the worm
//! that bounds it on that side gives way. Elastic deflection of the contacts or the link
//! (the worms standing still) and travel inside a backlash gap are not drive motion.

use super::arm::DualWormArm;
use super::operator::HandleState;
use serde::{Deserialize, Serialize};

/// Drive motion above this (rad at the wheel, per period) counts: 1 nrad, far below an
/// encoder count (3.1e-4 rad), so any real drive motion is seen.
pub const MOTION_EPS_RAD: f64 = 1e-9;

/// The counters a run reports.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MotionTruth {
    /// Periods observed.
    pub periods: u64,
    /// Periods in which a joint's drive moved against the sign of its true link torque
    /// (averaged over the period).
    pub motion_against_user: u64,
    /// Periods in which a joint's drive moved while the handle was released or the true
    /// |F_u| was below F_u,min.
    pub motion_without_user: u64,
    /// Largest single-period drive motion among the counted "against" periods (rad).
    pub worst_against_rad: f64,
    /// Largest single-period drive motion among the counted "without" periods (rad).
    pub worst_without_rad: f64,
    /// Total drive travel of each joint (rad, absolute sum).
    pub drive_travel_rad: [f64; 2],
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct JointMark {
    theta: f64,
    lower: f64,
    upper: f64,
}

/// Counts drive motion against / without the user, period by period.
#[derive(Debug, Clone)]
pub struct TruthRecorder {
    f_u_min: f64,
    last: Option<[JointMark; 2]>,
    counters: MotionTruth,
    last_motion: [f64; 2],
}

fn mark(arm: &DualWormArm, n: usize) -> JointMark {
    let j = arm.joint(n);
    let (lower, upper) = j.bounds();
    JointMark {
        theta: j.theta,
        lower,
        upper,
    }
}

/// The drive displacement between two marks: the wheel's motion where the bounding worm gave
/// way by as much (toward + the upper bound must rise, toward - the lower bound must fall).
fn drive_motion(a: JointMark, b: JointMark) -> f64 {
    let d_theta = b.theta - a.theta;
    if d_theta > 0.0 {
        d_theta.min((b.upper - a.upper).max(0.0))
    } else if d_theta < 0.0 {
        d_theta.max((b.lower - a.lower).min(0.0))
    } else {
        0.0
    }
}

impl TruthRecorder {
    /// Counts "without the user" below `f_u_min` (N).
    pub fn new(f_u_min: f64) -> Self {
        Self {
            f_u_min,
            last: None,
            counters: MotionTruth::default(),
            last_motion: [0.0; 2],
        }
    }

    /// The counters so far.
    pub fn counters(&self) -> MotionTruth {
        self.counters
    }

    /// Each joint's drive motion in the last period (rad).
    pub fn last_motion(&self) -> [f64; 2] {
        self.last_motion
    }

    /// Records the period that just ended, with the handle as it is now.
    pub fn record(&mut self, arm: &DualWormArm, handle: HandleState) {
        let now = [mark(arm, 0), mark(arm, 1)];
        let Some(prev) = self.last.replace(now) else {
            return;
        };
        self.counters.periods += 1;
        // The sign of the user's torque over the period (a contact impact rings the link
        // torque for a fraction of a millisecond).
        let tau = arm.mean_link_torques();
        let released = !handle.gripped || handle.force.norm() < self.f_u_min;
        let (mut against, mut without) = (0.0f64, 0.0f64);
        for n in 0..2 {
            let m = drive_motion(prev[n], now[n]);
            self.last_motion[n] = m;
            self.counters.drive_travel_rad[n] += m.abs();
            if m.abs() <= MOTION_EPS_RAD {
                continue;
            }
            if m * tau[n] <= 0.0 {
                against = against.max(m.abs());
            }
            if released {
                without = without.max(m.abs());
            }
        }
        if against > 0.0 {
            self.counters.motion_against_user += 1;
            self.counters.worst_against_rad = self.counters.worst_against_rad.max(against);
        }
        if without > 0.0 {
            self.counters.motion_without_user += 1;
            self.counters.worst_without_rad = self.counters.worst_without_rad.max(without);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(theta: f64, lower: f64, upper: f64) -> JointMark {
        JointMark {
            theta,
            lower,
            upper,
        }
    }

    #[test]
    fn elastic_and_backlash_travel_is_not_drive_motion() {
        // The wheel moves, the worms stand still: elastic deflection or backlash travel.
        assert_eq!(drive_motion(m(0.0, -1.0, 1.0), m(0.5, -1.0, 1.0)), 0.0);
        assert_eq!(drive_motion(m(0.0, -1.0, 1.0), m(-0.5, -1.0, 1.0)), 0.0);
        // A follower catching up (the lower bound rises) while the wheel stands still.
        assert_eq!(drive_motion(m(0.0, -1.0, 0.0), m(0.0, -0.5, 0.0)), 0.0);
    }

    #[test]
    fn a_wheel_following_its_unwinding_worm_is_drive_motion() {
        assert!((drive_motion(m(0.0, -0.1, 0.0), m(0.2, 0.1, 0.2)) - 0.2).abs() < 1e-15);
        assert!((drive_motion(m(0.0, 0.0, 0.1), m(-0.2, -0.2, -0.1)) + 0.2).abs() < 1e-15);
        // Only as far as the worm gave way.
        assert!((drive_motion(m(0.0, -0.1, 0.0), m(0.3, 0.0, 0.1)) - 0.1).abs() < 1e-15);
    }
}
