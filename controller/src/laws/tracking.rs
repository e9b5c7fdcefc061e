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

/// A law that tracks a reference with joint torques. Its state (integrators, observers) is
/// plain data: [`Tracking`] resets it by restoring the law as built.
pub trait Tracker: std::fmt::Debug + Send + Clone {
    /// One step of length `dt` (s).
    fn track(&mut self, input: &LawInput, dt: f64) -> Result<LawOutput, LawError>;
}

/// Implements [`Tracker`] for laws whose inherent `step(&LawInput, dt)` is their tracking
/// step (the laws of 001 and 002), so none of them repeats the forwarding.
macro_rules! tracks_by_step {
    ($($law:ty),* $(,)?) => {
        $(
            impl $crate::laws::Tracker for $law {
                fn track(
                    &mut self,
                    input: &$crate::laws::LawInput,
                    dt: f64,
                ) -> Result<$crate::laws::LawOutput, $crate::laws::LawError> {
                    self.step(input, dt)
                }
            }
        )*
    };
}
pub(crate) use tracks_by_step;

/// A pair of a settings table as a 2-vector.
pub(crate) fn v2(v: [f64; 2]) -> Vec2 {
    Vec2::new(v[0], v[1])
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
    /// The law as built, for `reset`.
    start: L,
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
            start: law.clone(),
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
        self.law = self.start.clone();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joint_reference::JointRef;
    use armloop_rt::EventLog;

    /// A law whose output depends on its history: an integrator of the joint-1 error.
    #[derive(Debug, Clone)]
    struct Integrator(f64);

    impl Tracker for Integrator {
        fn track(&mut self, input: &LawInput, dt: f64) -> Result<LawOutput, LawError> {
            let r = input
                .reference
                .joint(&Arm::new(&arm_params()), Elbow::Positive)?;
            self.0 += (r.q[0] - input.q[0]) * dt;
            Ok(LawOutput {
                tau: Vec2::new(self.0, 0.0),
                q_ref: r.q,
            })
        }
    }

    fn arm_params() -> arm_model::ArmParams {
        arm_model::ArmParams::from_toml_str(scenarios::builtin_arm("microbox").unwrap(), "microbox")
            .unwrap()
    }

    #[test]
    fn reset_restores_the_law_as_built_and_a_missing_reference_is_an_error() {
        let arm = Arm::new(&arm_params());
        let mut law = Tracking::new(Integrator(0.0), &arm, "i", "i".into(), Elbow::Positive);
        let m = Measurement {
            t_s: 0.0,
            q: Vec2::zeros(),
            dq: Vec2::zeros(),
            tau_act: Vec2::zeros(),
            motor_current: [0.0; 4],
            handle_force: Vec2::zeros(),
            deadman_closed: false,
        };
        let r = Reference::Joint(JointRef {
            q: Vec2::new(1.0, 0.5),
            dq: Vec2::zeros(),
            ddq: Vec2::zeros(),
        });
        let mut events = EventLog::with_capacity(4);
        let mut ctx = LawContext::new(0, &mut events);
        let first = law.step(&m, Some(&r), 0.1, &mut ctx).unwrap();
        let second = law.step(&m, Some(&r), 0.1, &mut ctx).unwrap();
        assert_ne!(first.demand, second.demand, "the law keeps state");
        law.reset();
        assert_eq!(law.step(&m, Some(&r), 0.1, &mut ctx).unwrap(), first);
        assert_eq!(first.x_ref, arm.forward(Vec2::new(1.0, 0.5)));
        assert_eq!(
            law.step(&m, None, 0.1, &mut ctx),
            Err(LawError::NoReference)
        );
    }
}
