//! One controller cycle as plain logic: sensor frame in, command out. The daemon's loop and
//! the offline simulator both run exactly this; it allocates nothing.

use crate::actuator::Actuator;
use crate::laws::{Law, LawError, LawInput};
use crate::safety::{SensorVerdict, SensorWatchdog};
use crate::trajectory::Trajectory;
use crate::velocity::VelocityEstimator;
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
    /// Motor values for [`CommandMode::MotorCurrent`] (A), else zero.
    pub motor: [f64; 4],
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

/// The controller's state across cycles.
#[derive(Debug, Clone)]
pub struct ControllerCycle {
    arm: Arm,
    law: Law,
    trajectory: Trajectory,
    actuator: Actuator,
    estimator: VelocityEstimator,
    watchdog: SensorWatchdog,
    period_s: f64,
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
        let law = Law::from_config(&s.controller, &arm)?;
        Some(Self {
            law,
            trajectory: Trajectory::from_config(&s.trajectory),
            actuator: Actuator::new(&s.controller.actuator),
            estimator: VelocityEstimator::new(&s.controller.velocity),
            watchdog: SensorWatchdog::new(s.safety.sensor_stale_cycles, s.safety.invalid_frame_limit),
            period_s: s.timing.period_ns() as f64 * 1e-9,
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
        self.watchdog.observe_sequence(sequence);
    }

    /// The plant process died: latch the fault now (takes effect from this cycle on).
    pub fn peer_died(&mut self, now_ns: u64, events: &mut EventLog) {
        self.watchdog.peer_died(now_ns, events);
    }

    /// The sensor watchdog (counts, fault).
    pub fn watchdog(&self) -> &SensorWatchdog {
        &self.watchdog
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
    pub fn step(&mut self, t_s: f64, now_ns: u64, frame: Option<&SensorFrame>, events: &mut EventLog) -> CycleOutput {
        let verdict = self.watchdog.check(frame, now_ns, events);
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
                self.estimator.step(q, measured, periods as f64 * self.period_s);
                self.last_used_sequence = f.header.sequence;
                self.last = Some(*f);
                fresh = true;
            }
        }
        let reference = self.trajectory.sample(t_s);
        let x_ref = reference.tip(&self.arm);
        let Some(used) = self.last else {
            return self.braking(Vec2::zeros(), x_ref, None, fresh);
        };
        let q = Vec2::new(used.q[0], used.q[1]);
        if verdict == SensorVerdict::Fault || self.law_fault {
            return self.braking(q, x_ref, Some(&used), fresh);
        }
        let input = LawInput {
            t_s,
            q,
            dq: self.estimator.estimate(),
            reference,
        };
        match self.law.step(&input, self.period_s) {
            Ok(out) => {
                let act = self.actuator.command(out.tau);
                CycleOutput {
                    tau: out.tau,
                    mode: act.mode,
                    motor: act.motor,
                    flags: command_flags::ENABLE,
                    q,
                    dq: input.dq,
                    q_ref: out.q_ref,
                    x: self.arm.forward(q),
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

    fn braking(&self, q: Vec2, x_ref: Vec2, used: Option<&SensorFrame>, fresh: bool) -> CycleOutput {
        let act = self.actuator.command(Vec2::zeros());
        CycleOutput {
            tau: Vec2::zeros(),
            mode: act.mode,
            motor: act.motor,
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
