//! The seam every control law implements: [`ControlLaw`]. A law is built from its own settings
//! table and the controller's nominal arm (see `registry`), steps from the whole decoded
//! measurement plus the reference to a [`Command`], emits its events through a
//! [`LawContext`], and declares how the safe stop treats it ([`StopPolicy`]). The controller
//! cycle holds a `Box<dyn ControlLaw>` and knows no law by name.

use crate::joint_reference::JointRef;
use crate::trajectory::Reference;
use arm_model::{Elbow, Vec2};
use armloop_rt::{Event, EventLog};
use ipc_types::{sensor_status, SensorFrame};

/// One cycle's measurement, decoded once from the sensor frame (typed, SI units). Sensors the
/// rig lacks read zero; a law that needs one checks the scenario's plant when it is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Scenario time (s).
    pub t_s: f64,
    /// Joint angles from the encoders (rad).
    pub q: Vec2,
    /// Estimated joint velocities (rad/s).
    pub dq: Vec2,
    /// Link torques from the strain gauges, tau_act (N m).
    pub tau_act: Vec2,
    /// Motor (armature) currents (A): alpha1, beta1, alpha2, beta2 on a dual-worm rig.
    pub motor_current: [f64; 4],
    /// The handle's force sensor, F_u (N).
    pub handle_force: Vec2,
    /// The handle's dead-man switch is closed.
    pub deadman_closed: bool,
}

impl Measurement {
    /// The measurement in frame `f` at scenario time `t_s`, with the estimated rates `dq`.
    pub fn decode(f: &SensorFrame, t_s: f64, dq: Vec2) -> Self {
        Self {
            t_s,
            q: Vec2::new(f.q[0], f.q[1]),
            dq,
            tau_act: Vec2::new(f.tau_act[0], f.tau_act[1]),
            motor_current: f.motor_current,
            handle_force: Vec2::new(f.handle_force[0], f.handle_force[1]),
            deadman_closed: f.has(sensor_status::DEADMAN_CLOSED),
        }
    }
}

/// What a law asks the actuators for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Demand {
    /// Joint torques (N m); the actuator interface of `[controller.actuator]` turns them into
    /// the rig's command (torques, or the Micro-Box rig's motor currents).
    JointTorque(Vec2),
    /// Motor torques of a worm-driven rig (N m at the worm): alpha1, beta1, alpha2, beta2.
    MotorTorque([f64; 4]),
}

impl Demand {
    /// The kind of this demand.
    pub fn kind(&self) -> DemandKind {
        match self {
            Self::JointTorque(_) => DemandKind::JointTorque,
            Self::MotorTorque(_) => DemandKind::MotorTorque,
        }
    }
}

/// Which actuators a law commands (checked against the plant before anything starts).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DemandKind {
    /// Joint torques ([`Demand::JointTorque`]).
    JointTorque,
    /// Worm motor torques ([`Demand::MotorTorque`]).
    MotorTorque,
}

/// What a law decides in one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The demand.
    pub demand: Demand,
    /// The direction the user should push the handle (unit vector; zero: none), 000's pointer.
    pub pointer: Vec2,
    /// The joint reference the law used (rad), for telemetry.
    pub q_ref: Vec2,
    /// The tip reference the law used (m), for telemetry and the tracking-error limit.
    pub x_ref: Vec2,
}

/// How the controlled stop after a latched fault treats the law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopPolicy {
    /// While the sensors are trustworthy, the law holds the joints where they were when the
    /// fault latched (a joint reference at rest, torques clamped to `tau_max`) for
    /// `[safety] hold_before_brake_s`, then the brake.
    HoldThenBrake,
    /// Brake on the first faulted cycle: the drive is self-locking (000's worms), so stopping
    /// the motors is the controlled stop.
    BrakeAtOnce,
}

/// Why a law could not produce a demand this cycle.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LawError {
    /// The reference (or the law's own path) left the workspace (IK failed).
    #[error("LawError::Unreachable: {0}")]
    Unreachable(#[from] arm_model::IkError),
    /// A Cartesian law at a singular pose (q2 = 0 or pi): M_x = J^-T M J^-1 does not exist.
    #[error("LawError::Singular: the Cartesian mass matrix does not exist at q2 = {q2} rad (stretched or folded arm)")]
    Singular { q2: f64 },
    /// A law's own path (000's guided circle) left the workspace (IK failed).
    #[error("LawError::PathUnreachable: {0}")]
    PathUnreachable(arm_model::IkError),
    /// A law that tracks a time reference was stepped without one.
    #[error("LawError::NoReference: the law tracks a time reference and the scenario has none")]
    NoReference,
}

/// What a law may touch besides its own state: the controller's event log, at this cycle's
/// time. Pushing an event does not allocate (the log is preallocated).
#[derive(Debug)]
pub struct LawContext<'a> {
    /// CLOCK_MONOTONIC time of this cycle (ns).
    pub now_ns: u64,
    events: &'a mut EventLog,
}

impl<'a> LawContext<'a> {
    /// A context at `now_ns` writing into `events`.
    pub fn new(now_ns: u64, events: &'a mut EventLog) -> Self {
        Self { now_ns, events }
    }

    /// Records an event of the law.
    pub fn event(
        &mut self,
        kind: impl Into<armloop_rt::EventKind>,
        reason: &'static str,
        value: f64,
    ) {
        self.events.push(Event {
            t_ns: self.now_ns,
            source: armloop_rt::EventSource::Controller,
            kind: kind.into(),
            reason,
            value,
        });
    }
}

/// A control law. `step` runs on the real-time path: it must not allocate, lock or block.
pub trait ControlLaw: std::fmt::Debug + Send {
    /// The law's name for reports (its registry name, e.g. "method1").
    fn name(&self) -> &'static str;

    /// The law's name with its variant, for reports (may allocate; not on the loop path).
    fn describe(&self) -> String {
        self.name().to_string()
    }

    /// Which actuators the law commands.
    fn demand_kind(&self) -> DemandKind {
        DemandKind::JointTorque
    }

    /// How the safe stop treats the law.
    fn stop_policy(&self) -> StopPolicy {
        StopPolicy::HoldThenBrake
    }

    /// True if the law follows the scenario's time trajectory (then it must have one).
    fn tracks_reference(&self) -> bool {
        true
    }

    /// The IK branch on which the law tracks a Cartesian reference (the start-up check
    /// samples the whole reference on it).
    fn elbow(&self) -> Elbow {
        Elbow::Positive
    }

    /// True if the law holds on the handle by itself (the dead-man switch and the force band
    /// of `[safety.handle]`, with its own margin and events): the watchdog then leaves the
    /// handle's events to it, and still holds every law on the same thresholds (a law whose
    /// tip reference moves while the handle holds is braked).
    fn watches_handle(&self) -> bool {
        false
    }

    /// One control step of length `dt` (s) on measurement `m` and, for a law that tracks
    /// one, the reference now (`None`: the scenario has no time trajectory).
    fn step(
        &mut self,
        m: &Measurement,
        reference: Option<&Reference>,
        dt: f64,
        ctx: &mut LawContext<'_>,
    ) -> Result<Command, LawError>;

    /// The safe stop of [`StopPolicy::HoldThenBrake`]: hold the joints at `q_hold` (rad) at
    /// rest. By default the law's own `step` on that joint reference.
    fn hold_at(
        &mut self,
        m: &Measurement,
        q_hold: Vec2,
        dt: f64,
        ctx: &mut LawContext<'_>,
    ) -> Result<Command, LawError> {
        let hold = Reference::Joint(JointRef {
            q: q_hold,
            dq: Vec2::zeros(),
            ddq: Vec2::zeros(),
        });
        self.step(m, Some(&hold), dt, ctx)
    }

    /// Forgets every state the law gathered (integrators, path progress), as at start.
    fn reset(&mut self);
}
