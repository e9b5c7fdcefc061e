//! The guided-motion law of paper 000 (Reedman & Bouazza-Marouf, 2004): the user pushes the
//! handle; the path parameter of the predefined path advances at the speed eq. (2) gives
//! for |F_u|, only while the dead-man switch is closed and the push satisfies eq. (1) for
//! both joints; each joint's two worms are driven by the backlash-cancelling computed-torque
//! laws (14)-(21); every command carries the pointer, the direction to push next.
//!
//! Joint reversal points (SEEDS-SPEC §1.2 (a)): where a joint's motion changes sign, eq. (1)
//! asks for the opposite torque sign the instant after. The law brakes the path smoothly
//! into each reversal point, stops there, points to the next cone, and moves on once the
//! user's push has turned to satisfy eq. (1) for the motion to come; so no joint ever moves
//! against its torque, and the arm does not lock at reversal points.

pub mod config;
pub mod gate;
pub mod monitor;
pub mod path;
pub mod pointer;
mod seam;
pub mod unwinding;
pub mod velocity_law;
pub mod worm_model;

pub use config::{ReedmanConfig, UnwindingGains};
pub use gate::DirectionGate;
pub use monitor::{HandleEvents, HandleMonitor};
pub use path::GuidedCircle;
pub use pointer::cone_pointer;
pub use seam::reedman_guided;
pub use unwinding::{JointDemand, JointMeasurement, Mode, UnwindingLaw, UnwindingSettings};
pub use velocity_law::VelocityLaw;
pub use worm_model::WormJointModel;

use arm_model::{Arm, IkError, Vec2};
use crate::laws::Measurement;
use armloop_rt::GuidanceEvent;
use scenarios::{GuidedCircleConfig, HandleConfig};

/// Events of one cycle, for the controller's EventLog.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReedmanEvents {
    /// The handle's transitions.
    pub handle: HandleEvents,
    /// The push stopped satisfying eq. (1) (while held above F_u,min).
    pub direction_blocked: bool,
}

impl ReedmanEvents {
    /// (event, reason) of every event raised, in a fixed order.
    pub fn list(&self) -> [Option<(GuidanceEvent, &'static str)>; 4] {
        let e = |on: bool, kind: GuidanceEvent, reason: &'static str| on.then_some((kind, reason));
        [
            e(self.handle.force_over_max, GuidanceEvent::ForceOverMax, "the user force exceeds the maximum allowable force (000 Sec. 7); alarm"),
            e(self.handle.deadman_released, GuidanceEvent::DeadmanReleased, "the dead-man switch opened; the demand stops and the arm holds"),
            e(self.handle.force_below_min, GuidanceEvent::ForceBelowMin, "|F_u| fell below F_u,min (000 eq. (2)); the demand stops and the arm holds"),
            e(self.direction_blocked, GuidanceEvent::DirectionBlocked, "a joint's measured torque lacks the sign of its desired motion (000 eq. (1)); holding"),
        ]
    }
}

/// What the law decides each cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReedmanOutput {
    /// Motor torques (N m): alpha1, beta1, alpha2, beta2.
    pub motor: [f64; 4],
    /// Unit push direction for the user (zero: none).
    pub pointer: Vec2,
    /// Joint reference (rad).
    pub q_ref: Vec2,
    /// Tip reference P(s) (m).
    pub x_ref: Vec2,
    /// Path parameter travelled since the start (m).
    pub progress: f64,
    /// Path speed s' (m/s).
    pub path_speed: f64,
    /// The demand is advancing.
    pub moving: bool,
    /// |F_u| exceeds the maximum allowable force.
    pub alarm: bool,
    /// Each joint's mode.
    pub modes: [Mode; 2],
    /// Events raised this cycle.
    pub events: ReedmanEvents,
}

/// The law's state.
#[derive(Debug, Clone, PartialEq)]
pub struct ReedmanGuided {
    path: GuidedCircle,
    speed: VelocityLaw,
    gate: DirectionGate,
    monitor: HandleMonitor,
    law: UnwindingLaw,
    arm: Arm,
    path_accel: f64,
    hold_margin: f64,
    torque_constant: f64,
    laps: f64,
    s: f64,
    s_start: f64,
    s_dot: f64,
    started: bool,
    was_blocked: bool,
    pointer: Vec2,
}

impl ReedmanGuided {
    /// The law of `[law]` (`c`) with the force band of `[safety.handle]` (`handle`) on the
    /// predefined path `path`, with the controller's nominal `arm`. Fails if the path leaves
    /// the reach of the IK branch.
    pub fn new(
        c: &ReedmanConfig,
        handle: &HandleConfig,
        path: &GuidedCircleConfig,
        arm: &Arm,
    ) -> Result<Self, IkError> {
        let circle = GuidedCircle::new(path, arm, c.elbow)?;
        Ok(Self {
            path: circle,
            speed: VelocityLaw {
                f_min: handle.f_u_min,
                f_max: c.f_u_max,
                v_max: c.v_d_max,
            },
            gate: DirectionGate::new(c.gate_open_margin, c.gate_close_margin),
            monitor: HandleMonitor::new(handle.f_u_min, handle.f_u_alarm, c.hold_force_margin),
            law: UnwindingLaw::from_config(c, c.single_worm),
            arm: arm.clone(),
            path_accel: c.path_accel,
            hold_margin: c.hold_force_margin,
            torque_constant: c.torque_constant,
            laps: c.laps,
            s: 0.0,
            s_start: 0.0,
            s_dot: 0.0,
            started: false,
            was_blocked: false,
            pointer: Vec2::zeros(),
        })
    }

    /// The path.
    pub fn path(&self) -> &GuidedCircle {
        &self.path
    }

    /// Path travelled since the start (m).
    pub fn progress(&self) -> f64 {
        self.s - self.s_start
    }

    /// The handle monitor (alarm counts).
    pub fn monitor(&self) -> &HandleMonitor {
        &self.monitor
    }

    /// The signs of the joints' motion leaving `s`, or at the end of the path those of the
    /// motion that reached it.
    fn direction(&self, s: f64, at_end: bool) -> Result<[f64; 2], IkError> {
        self.path.direction(if at_end { s - 2e-9 } else { s })
    }

    /// One cycle of `dt` seconds on the whole measurement `input` (encoders, gauges,
    /// armature currents, handle).
    pub fn step(&mut self, input: &Measurement, dt: f64) -> Result<ReedmanOutput, IkError> {
        if !self.started {
            // The path parameter starts at the path point nearest the arm.
            self.s = self.path.nearest(self.arm.forward(input.q));
            self.s_start = self.s;
            self.started = true;
        }
        let s_end = self.s_start + self.laps * self.path.lap_length();
        let force = input.handle_force.norm();
        let mut events = ReedmanEvents {
            handle: self.monitor.update(input.deadman_closed, force),
            direction_blocked: false,
        };
        let at_end = self.s >= s_end - 1e-12;
        // The signs of the motion to come (at the end: of the motion that got there), and the
        // gate of eq. (1) on the gauges, per joint.
        let sigma = self.direction(self.s, at_end)?;
        // No motion without the user: the dead-man switch closed and |F_u| at least F_u,min,
        // with a margin so that the drives have stopped before |F_u| reaches F_u,min; and none
        // while |F_u| is above the maximum allowable force (the alarm stops guided motion: a
        // push that hard is a collision or a struggle, not guidance). The watchdog holds on the
        // same [safety.handle] thresholds for every law; this law's margins make it stop first.
        let user = input.deadman_closed
            && force >= self.speed.f_min + self.hold_margin
            && !self.monitor.alarm();
        let directions = self.gate.check(sigma, [input.tau_act[0], input.tau_act[1]]);
        let joint_ok = self.gate.joints();
        let blocked = user && !directions && !at_end;
        events.direction_blocked = blocked && !self.was_blocked;
        self.was_blocked = blocked;

        // 000 eq. (2) speed, braked smoothly into the next stop (a joint reversal point or the
        // end of the path); an open gate lets the speed rise at path_accel, a closed one
        // stops the demand at once.
        let mut v = if user && directions && !at_end {
            self.speed.speed(force)
        } else {
            0.0
        };
        let stop = self.path.next_reversal(self.s).min(s_end);
        v = v.min((2.0 * self.path_accel * (stop - self.s).max(0.0)).sqrt());
        let previous = self.s_dot;
        self.s_dot = if v < self.s_dot {
            v
        } else {
            (self.s_dot + self.path_accel * dt).min(v)
        };
        let mut s_new = self.s + self.s_dot * dt;
        if s_new >= stop - 1e-9 && self.s_dot > 0.0 {
            s_new = stop;
            self.s_dot = 0.0;
        }
        let s_ddot = ((self.s_dot - previous) / dt).clamp(-self.path_accel, self.path_accel);
        self.s = s_new;
        let moving = self.s_dot > 0.0;
        let at_end_now = self.s >= s_end - 1e-12;

        // Joint demands: q_d = IK(P(s)), q_d' = J^-1 P' s', q_d'' = J^-1 (P'' s'^2 + P' s'' - J' q_d').
        let pj = self.path.joint(self.s)?;
        let dq_d = pj.dq_ds * self.s_dot;
        let j_dot = self.arm.jacobian_dot(pj.q, dq_d);
        let acc = self.path.curvature(self.s) * self.s_dot * self.s_dot
            + self.path.tangent(self.s) * s_ddot
            - j_dot * dq_d;
        let ddq_d = pj
            .jacobian
            .try_inverse()
            .map(|j_inv| j_inv * acc)
            .unwrap_or_else(Vec2::zeros);
        let sigma_now = self.direction(self.s, at_end_now)?;
        let mut motor = [0.0; 4];
        for n in 0..2 {
            // Joint n is driven while eq. (1) holds for it and the user is there: along the
            // advancing path, or catching up with a path that stopped (a joint that just
            // reached its reversal point waits for the gate of its new direction).
            let lagging = sigma_now[n] * (pj.q[n] - input.q[n]) > 0.0;
            let demand = JointDemand {
                q: pj.q[n],
                dq: dq_d[n],
                ddq: ddq_d[n],
                moving: user && joint_ok[n] && sigma_now[n] == sigma[n] && (moving || lagging),
            };
            let m = JointMeasurement {
                q: input.q[n],
                dq: input.dq[n],
                tau_act: input.tau_act[n],
                motor: [
                    self.torque_constant * input.motor_current[2 * n],
                    self.torque_constant * input.motor_current[2 * n + 1],
                ],
            };
            let c = self.law.joint(n, sigma_now[n], &demand, &m, dt);
            motor[2 * n] = c.motor[0];
            motor[2 * n + 1] = c.motor[1];
        }
        // The pointer: the middle of the cone of forces eq. (1) accepts for the next motion.
        let p = cone_pointer(&pj.jacobian, sigma_now);
        if p.norm() > 0.0 {
            self.pointer = p;
        }
        Ok(ReedmanOutput {
            motor,
            pointer: if at_end_now {
                Vec2::zeros()
            } else {
                self.pointer
            },
            q_ref: pj.q,
            x_ref: self.path.point(self.s),
            progress: self.s - self.s_start,
            path_speed: self.s_dot,
            moving,
            alarm: self.monitor.alarm(),
            modes: self.law.modes(),
            events,
        })
    }
}

#[cfg(test)]
mod tests;
