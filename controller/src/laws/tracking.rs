//! The joint-torque tracking laws of papers 001 and 002 share one shape: joint state and a
//! reference in, joint torques out. They implement the small [`Tracker`] trait; [`Tracking`]
//! makes any of them a [`ControlLaw`] (reference required, joint-torque demand, hold then
//! brake), so none of them repeats the seam.

use super::law::{Command, ControlLaw, Demand, LawContext, LawError, Measurement};
use crate::trajectory::Reference;
use arm_model::{Arm, Elbow, Vec2};

/// What a tracking law sees each cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawInput {
    /// Scenario time (s).
    pub t_s: f64,
    /// Measured joint angles (rad).
    pub q: Vec2,
    /// Estimated joint velocities (rad/s).
    pub dq: Vec2,
    /// The reference now.
    pub reference: Reference,
}

/// What a tracking law decides each cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawOutput {
    /// Joint torques to command (N m).
    pub tau: Vec2,
    /// The joint reference the law used (rad), for telemetry.
    pub q_ref: Vec2,
}

/// A law that tracks a reference with joint torques.
pub trait Tracker: std::fmt::Debug + Send {
    /// One step of length `dt` (s).
    fn track(&mut self, input: &LawInput, dt: f64) -> Result<LawOutput, LawError>;
    /// Forgets the law's state (integrators, observers).
    fn reset(&mut self) {}
}

/// The joint reference shown in telemetry for a Cartesian law: IK of the tip reference on the
/// positive branch, or the measured angles where the IK fails.
pub(crate) fn q_ref_for_telemetry(arm: &Arm, r: &Reference, q: Vec2) -> Vec2 {
    r.joint(arm, Elbow::of(q[1])).map(|j| j.q).unwrap_or(q)
}

/// A [`Tracker`] as a [`ControlLaw`].
#[derive(Debug)]
pub struct Tracking<L> {
    law: L,
    arm: Arm,
    name: &'static str,
    description: String,
    elbow: Elbow,
}

impl<L: Tracker> Tracking<L> {
    /// `law` named `name` (its registry name), described as `description`, tracking Cartesian
    /// references on `elbow`, on the controller's nominal `arm` (for the telemetry x_ref).
    pub fn new(law: L, arm: &Arm, name: &'static str, description: String, elbow: Elbow) -> Self {
        Self {
            law,
            arm: arm.clone(),
            name,
            description,
            elbow,
        }
    }

    /// The law inside.
    pub fn inner(&self) -> &L {
        &self.law
    }
}

impl<L: Tracker> ControlLaw for Tracking<L> {
    fn name(&self) -> &'static str {
        self.name
    }

    fn describe(&self) -> String {
        self.description.clone()
    }

    fn elbow(&self) -> Elbow {
        self.elbow
    }

    fn step(
        &mut self,
        m: &Measurement,
        reference: Option<&Reference>,
        dt: f64,
        _ctx: &mut LawContext<'_>,
    ) -> Result<Command, LawError> {
        let reference = *reference.ok_or(LawError::NoReference)?;
        let input = LawInput {
            t_s: m.t_s,
            q: m.q,
            dq: m.dq,
            reference,
        };
        let out = self.law.track(&input, dt)?;
        Ok(Command {
            demand: Demand::JointTorque(out.tau),
            pointer: Vec2::zeros(),
            q_ref: out.q_ref,
            x_ref: reference.tip(&self.arm),
        })
    }

    fn reset(&mut self) {
        self.law.reset();
    }
}
