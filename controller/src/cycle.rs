//! One controller cycle as plain logic: sensor frame in, command out. The daemon's loop and
//! the offline simulator both run exactly this; it allocates nothing.

use crate::actuator::Actuator;
use crate::deadline::DeadlinePolicy;
use crate::laws::{Law, LawError, LawInput};
use crate::limits::Limits;
use crate::safety::{SensorVerdict, SensorWatchdog};
use crate::trajectory::Reference;
use crate::trajectory::Trajectory;
use crate::velocity::VelocityEstimator;
use crate::watchdog::{HandleLimits, LawCheck, Permission, Watchdog, WatchdogConfig};
use arm_model::{Arm, Vec2};
use armloop_rt::{Event, EventLog};
use ipc_types::{command_flags, sensor_status, CommandMode, SensorFrame};
use scenarios::Scenario;

/// What one cycle decided, and what telemetry records of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleOutput {
    /// Joint torques to command (N m); zero when braking.
    pub tau: Vec2,
    /// How the command frame's actuation reads (joint torques or motor currents).
    pub mode: CommandMode,
    /// Motor values for [`CommandMode::MotorCurrent`] (A) or [`CommandMode::MotorTorque`]
    /// (N m), else zero.
    pub motor: [f64; 4],
    /// The direction the user should push the handle (unit vector; zero: none), for 000.
    pub pointer: [f64; 2],
    /// [`command_flags`] to send.
    pub flags: u32,
    /// Measured joint angles used (rad).
    pub q: Vec2,
    /// Estimated joint velocities (rad/s).
    pub dq: Vec2,
    /// Joint reference (rad).
    pub q_ref: Vec2,
    /// Measured tip position (m).
    pub x: Vec2,
    /// Reference tip position (m).
    pub x_ref: Vec2,
    /// Sequence number of the sensor frame used (0 = none yet).
    pub sensor_sequence: u64,
    /// Status bits of that frame.
    pub sensor_status: u32,
    /// Sample time of that frame (ns).
    pub sensor_sample_ns: u64,
    /// Plant-side round trip that frame reported (ns).
    pub round_trip_ns: u64,
    /// True if the frame was new this cycle.
    pub fresh: bool,
}

impl CycleOutput {
    /// The command frame of this cycle: sequence `sequence`, sampled at `sample_ns`, echoing
    /// the sensor frame it used. The caller sets the publish time (and its sender pid).
    pub fn command(&self, sequence: u64, sample_ns: u64) -> ipc_types::CommandFrame {
        let mut cmd = ipc_types::CommandFrame::zeroed();
        cmd.header.sequence = sequence;
        cmd.header.sample_time_ns = sample_ns;
        cmd.header.echo_sequence = self.sensor_sequence;
        cmd.header.echo_sample_time_ns = self.sensor_sample_ns;
        cmd.flags = self.flags;
        cmd.tau = [self.tau[0], self.tau[1]];
        cmd.mode = self.mode as u32;
        cmd.motor = self.motor;
        cmd.pointer = self.pointer;
        cmd
    }

    /// The telemetry frame of this cycle: everything the cycle decided, at scenario time
    /// `t_s`, cycle `index` released at `release_ns`. The caller adds the timing figures and
    /// the header's sequence and publish time.
    pub fn telemetry(&self, t_s: f64, index: u64, release_ns: u64) -> ipc_types::TelemetryFrame {
        let mut tf = ipc_types::TelemetryFrame::zeroed();
        tf.header.sample_time_ns = release_ns;
        tf.header.echo_sequence = self.sensor_sequence;
        tf.header.echo_sample_time_ns = self.sensor_sample_ns;
        tf.cycle = index;
        tf.release_ns = release_ns;
        tf.round_trip_ns = self.round_trip_ns;
        tf.t_s = t_s;
        tf.q = [self.q[0], self.q[1]];
        tf.dq = [self.dq[0], self.dq[1]];
        tf.q_ref = [self.q_ref[0], self.q_ref[1]];
        tf.x = [self.x[0], self.x[1]];
        tf.x_ref = [self.x_ref[0], self.x_ref[1]];
        tf.tau = [self.tau[0], self.tau[1]];
        tf.sensor_sequence = self.sensor_sequence;
        tf.sensor_status = self.sensor_status;
        tf.command_flags = self.flags;
        tf
    }
}

/// The controller's state across cycles.
#[derive(Debug, Clone)]
pub struct ControllerCycle {
    arm: Arm,
    law: Law,
    trajectory: Trajectory,
    actuator: Actuator,
    estimator: VelocityEstimator,
    watchdog: Watchdog,
    period_s: f64,
    /// Reference time: advances only while the watchdog lets the arm move, so a hold
    /// (dead-man's handle) freezes the reference where it is.
    ref_time_s: f64,
    last_t_s: Option<f64>,
    /// Controlled stop: how long a fault holds before it brakes, and where it holds.
    hold_before_brake_s: f64,
    tau_max: Option<[f64; 2]>,
    fault_hold: Option<(f64, Vec2)>,
    last: Option<SensorFrame>,
    last_used_sequence: u64,
    law_fault: bool,
    law_fault_kind: &'static str,
}

impl ControllerCycle {
    /// The controller a scenario describes. `None` if its law table is missing (validation
    /// reports that before anything starts).
    pub fn from_scenario(s: &Scenario) -> Option<Self> {
        let arm = Arm::new(&s.arm);
        let law = Law::from_scenario(s, &arm)?;
        Some(Self {
            law,
            trajectory: Trajectory::from_config(&s.trajectory),
            actuator: Actuator::new(&s.controller.actuator),
            estimator: VelocityEstimator::new(&s.controller.velocity),
            watchdog: Watchdog::new(&watchdog_config(&s.safety, s.timing.period_ns())),
            period_s: s.timing.period_ns() as f64 * 1e-9,
            ref_time_s: 0.0,
            last_t_s: None,
            hold_before_brake_s: s.safety.hold_before_brake_s,
            tau_max: s.safety.limits.tau_max,
            fault_hold: None,
            arm,
            last: None,
            last_used_sequence: 0,
            law_fault: false,
            law_fault_kind: "reference_unreachable",
        })
    }

    /// The trajectory.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// The law's name.
    pub fn law_name(&self) -> &'static str {
        self.law.name()
    }

    /// The law's name with its variant (e.g. which WOB nominal inertia).
    pub fn law_description(&self) -> String {
        self.law.describe()
    }

    /// The actuator interface's description.
    pub fn actuator_description(&self) -> String {
        self.actuator.describe()
    }

    /// The velocity estimator's description.
    pub fn estimator_name(&self) -> String {
        self.estimator.describe()
    }

    /// Notes every received sensor frame's sequence number (gap counting).
    pub fn observe_sequence(&mut self, sequence: u64) {
        self.watchdog.sensor_mut().observe_sequence(sequence);
    }

    /// The plant process died: latch the fault now (takes effect from this cycle on).
    pub fn peer_died(&mut self, now_ns: u64, events: &mut EventLog) {
        self.watchdog.sensor_mut().peer_died(now_ns, events);
    }

    /// An explicit re-arm is under way: tolerate the plant's latched brake for `frames` frames.
    pub fn expect_rearm(&mut self, frames: u32) {
        self.watchdog.sensor_mut().expect_rearm(frames);
    }

    /// The operator pressed stop: latch `operator_stop` (a controlled stop, then the brake).
    pub fn operator_stop(&mut self, now_ns: u64, events: &mut EventLog) {
        self.watchdog.sensor_mut().operator_stop(now_ns, events);
    }

    /// Takes this cycle's deadline outcome (`skipped` releases before it, `missed` its own
    /// deadline); too many latch `deadline_fault` from the next cycle on.
    pub fn on_deadline(&mut self, skipped: u64, missed: bool, now_ns: u64, events: &mut EventLog) {
        self.watchdog.on_deadline(skipped, missed, now_ns, events);
    }

    /// The sensor watchdog (counts, fault).
    pub fn watchdog(&self) -> &SensorWatchdog {
        self.watchdog.sensor()
    }

    /// The reference time reached (s): the scenario time minus every held moment.
    pub fn reference_time_s(&self) -> f64 {
        self.ref_time_s
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<&'static str> {
        if self.law_fault {
            Some(self.law_fault_kind)
        } else {
            self.watchdog.fault()
        }
    }

    /// Runs one cycle at scenario time `t_s` with the newest frame received (if any).
    pub fn step(
        &mut self,
        t_s: f64,
        now_ns: u64,
        frame: Option<&SensorFrame>,
        events: &mut EventLog,
    ) -> CycleOutput {
        let (verdict, permission) =
            self.watchdog
                .before_law(frame, self.last.as_ref(), now_ns, events);
        let mut fresh = false;
        if verdict == SensorVerdict::Fresh {
            if let Some(f) = frame {
                let q = Vec2::new(f.q[0], f.q[1]);
                let measured = f
                    .has(sensor_status::HAS_VELOCITY)
                    .then(|| Vec2::new(f.dq[0], f.dq[1]));
                let periods = if self.last_used_sequence == 0 {
                    1
                } else {
                    f.header.sequence - self.last_used_sequence
                };
                self.estimator
                    .step(q, measured, periods as f64 * self.period_s);
                self.last_used_sequence = f.header.sequence;
                self.last = Some(*f);
                fresh = true;
            }
        }
        // The reference advances only while the arm may move; on hold it rests where it is.
        let dt = self
            .last_t_s
            .map(|last| (t_s - last).max(0.0))
            .unwrap_or(0.0);
        self.last_t_s = Some(t_s);
        if permission == Permission::Run {
            self.ref_time_s += dt;
        }
        let mut reference = self.trajectory.sample(self.ref_time_s);
        if permission == Permission::Hold {
            reference = at_rest(reference);
        }
        let x_ref = reference.tip(&self.arm);
        let Some(used) = self.last else {
            return self.braking(Vec2::zeros(), x_ref, None, fresh);
        };
        let q = Vec2::new(used.q[0], used.q[1]);
        if verdict == SensorVerdict::Fault || permission == Permission::Brake || self.law_fault {
            return self.safe_stop(t_s, q, x_ref, &used, fresh);
        }
        if let Law::ReedmanGuided(g) = &mut self.law {
            // 000: the law reads the whole frame (gauges, currents, handle) and commands the
            // worm motors; it holds by itself when the handle or eq. (1) says so.
            let dq = self.estimator.estimate();
            return match crate::laws::reedman::step_on_frame(
                g,
                &used,
                dq,
                self.period_s,
                now_ns,
                events,
            ) {
                Ok(o) => {
                    let x = self.arm.forward(q);
                    // The scenario's limits (angles, rates, tracking error); the joint-torque
                    // limit sees zero, the worm motors are limited by the law itself.
                    let error = (o.x_ref - x).norm();
                    if self.watchdog.after_law(
                        permission,
                        &LawCheck {
                            q,
                            dq,
                            tau: Vec2::zeros(),
                            tracking_error_m: error,
                        },
                        now_ns,
                        events,
                    ) == Permission::Brake
                    {
                        return self.braking(q, o.x_ref, Some(&used), fresh);
                    }
                    CycleOutput {
                        tau: Vec2::zeros(),
                        mode: CommandMode::MotorTorque,
                        motor: o.motor,
                        pointer: [o.pointer[0], o.pointer[1]],
                        flags: command_flags::ENABLE,
                        q,
                        dq,
                        q_ref: o.q_ref,
                        x,
                        x_ref: o.x_ref,
                        sensor_sequence: used.header.sequence,
                        sensor_status: used.status,
                        sensor_sample_ns: used.header.sample_time_ns,
                        round_trip_ns: used.round_trip_ns,
                        fresh,
                    }
                }
                Err(_) => {
                    self.law_fault = true;
                    events.push(Event {
                        t_ns: now_ns,
                        source: "controller",
                        kind: "limit_exceeded",
                        reason: "the guided path left the workspace (IK failed); braking",
                        value: t_s,
                    });
                    self.braking(q, x_ref, Some(&used), fresh)
                }
            };
        }
        let input = LawInput {
            t_s,
            q,
            dq: self.estimator.estimate(),
            reference,
        };
        match self.law.step(&input, self.period_s) {
            Ok(out) => {
                let x = self.arm.forward(q);
                let error = (x_ref - x).norm();
                let check = LawCheck {
                    q,
                    dq: input.dq,
                    tau: out.tau,
                    tracking_error_m: error,
                };
                if self.watchdog.after_law(permission, &check, now_ns, events) == Permission::Brake
                {
                    return self.safe_stop(t_s, q, x_ref, &used, fresh);
                }
                let act = self.actuator.command(out.tau);
                CycleOutput {
                    tau: out.tau,
                    mode: act.mode,
                    motor: act.motor,
                    pointer: [0.0; 2],
                    flags: command_flags::ENABLE,
                    q,
                    dq: input.dq,
                    q_ref: out.q_ref,
                    x,
                    x_ref,
                    sensor_sequence: used.header.sequence,
                    sensor_status: used.status,
                    sensor_sample_ns: used.header.sample_time_ns,
                    round_trip_ns: used.round_trip_ns,
                    fresh,
                }
            }
            Err(e) => {
                self.law_fault = true;
                let reason = match e {
                    LawError::Unreachable(_) => {
                        "the reference left the workspace (IK failed); braking"
                    }
                    LawError::Singular { .. } => {
                        self.law_fault_kind = "singular_pose";
                        "a Cartesian law reached a singular pose (q2 = 0 or pi: no M_x); braking"
                    }
                };
                events.push(Event {
                    t_ns: now_ns,
                    source: "controller",
                    kind: "limit_exceeded",
                    reason,
                    value: t_s,
                });
                self.braking(q, x_ref, Some(&used), fresh)
            }
        }
    }

    /// After a latched fault: hold where the arm was for `hold_before_brake_s` if the sensors
    /// are still trustworthy (torque clamped to the limits), then brake.
    fn safe_stop(
        &mut self,
        t_s: f64,
        q: Vec2,
        x_ref: Vec2,
        used: &SensorFrame,
        fresh: bool,
    ) -> CycleOutput {
        let sensor_fault = matches!(
            self.fault(),
            Some("sensor_stale" | "invalid_frame" | "sequence_gap" | "plant_braked") | None
        );
        let (since, q_hold) = *self.fault_hold.get_or_insert((t_s, q));
        // 000's worm-driven arm: its self-locking worms are the controlled stop; brake at once.
        let self_locking = matches!(self.law, Law::ReedmanGuided(_));
        if sensor_fault || self_locking || t_s - since >= self.hold_before_brake_s {
            return self.braking(q, x_ref, Some(used), fresh);
        }
        let input = LawInput {
            t_s,
            q,
            dq: self.estimator.estimate(),
            reference: Reference::Joint(crate::joint_reference::JointRef {
                q: q_hold,
                dq: Vec2::zeros(),
                ddq: Vec2::zeros(),
            }),
        };
        let Ok(out) = self.law.step(&input, self.period_s) else {
            return self.braking(q, x_ref, Some(used), fresh);
        };
        let mut tau = out.tau;
        if let Some(max) = self.tau_max {
            for i in 0..2 {
                tau[i] = tau[i].clamp(-max[i], max[i]);
            }
        }
        if !tau.iter().all(|v| v.is_finite()) {
            return self.braking(q, x_ref, Some(used), fresh);
        }
        let act = self.actuator.command(tau);
        CycleOutput {
            tau,
            mode: act.mode,
            motor: act.motor,
            flags: command_flags::ENABLE,
            q,
            dq: input.dq,
            q_ref: q_hold,
            x: self.arm.forward(q),
            x_ref: self.arm.forward(q_hold),
            pointer: [0.0; 2],
            sensor_sequence: used.header.sequence,
            sensor_status: used.status,
            sensor_sample_ns: used.header.sample_time_ns,
            round_trip_ns: used.round_trip_ns,
            fresh,
        }
    }

    fn braking(
        &self,
        q: Vec2,
        x_ref: Vec2,
        used: Option<&SensorFrame>,
        fresh: bool,
    ) -> CycleOutput {
        let act = self.actuator.command(Vec2::zeros());
        CycleOutput {
            tau: Vec2::zeros(),
            mode: act.mode,
            motor: act.motor,
            pointer: [0.0; 2],
            flags: command_flags::BRAKE,
            q,
            dq: self.estimator.estimate(),
            q_ref: q,
            x: self.arm.forward(q),
            x_ref,
            sensor_sequence: used.map(|f| f.header.sequence).unwrap_or(0),
            sensor_status: used.map(|f| f.status).unwrap_or(0),
            sensor_sample_ns: used.map(|f| f.header.sample_time_ns).unwrap_or(0),
            round_trip_ns: used.map(|f| f.round_trip_ns).unwrap_or(0),
            fresh,
        }
    }
}

/// The same reference point with zero velocity and acceleration (a hold).
fn at_rest(r: Reference) -> Reference {
    match r {
        Reference::Cartesian(mut c) => {
            c.v = Vec2::zeros();
            c.a = Vec2::zeros();
            Reference::Cartesian(c)
        }
        Reference::Joint(mut j) => {
            j.dq = Vec2::zeros();
            j.ddq = Vec2::zeros();
            Reference::Joint(j)
        }
    }
}

/// The watchdog a scenario's `[safety]` table describes.
pub fn watchdog_config(s: &scenarios::SafetyConfig, period_ns: u64) -> WatchdogConfig {
    WatchdogConfig {
        sensor_stale_cycles: s.sensor_stale_cycles_at(period_ns),
        invalid_frame_limit: s.invalid_frame_limit,
        deadline: DeadlinePolicy {
            max_consecutive: s.deadline.max_consecutive,
            max_in_window: s.deadline.max_in_window,
            window_cycles: s.deadline.window_cycles,
        },
        limits: Limits {
            q_min: s.limits.q_min,
            q_max: s.limits.q_max,
            dq_max: s.limits.dq_max,
            tau_max: s.limits.tau_max,
            tracking_error_max_m: s.limits.tracking_error_max_m,
        },
        handle: s.handle.map(|h| HandleLimits {
            f_u_min: h.f_u_min,
            f_u_alarm: h.f_u_alarm,
        }),
    }
}
