//! Control laws: plain `step` code (no IPC, no clock, no allocation). Each law takes the
//! measured joint state and the Cartesian reference and returns joint torques.

mod method1;

pub use method1::Method1;

use crate::trajectory::CartesianRef;
use arm_model::{Arm, Vec2};
use scenarios::{ControllerConfig, LawKind};

/// What a law sees each cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawInput {
    /// Measured joint angles (rad).
    pub q: Vec2,
    /// Estimated joint velocities (rad/s).
    pub dq: Vec2,
    /// The tip reference now.
    pub reference: CartesianRef,
}

/// What a law decides each cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawOutput {
    /// Joint torques to command (N m).
    pub tau: Vec2,
    /// The joint reference the law used (rad), for telemetry.
    pub q_ref: Vec2,
}

/// Why a law could not produce a torque this cycle.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LawError {
    /// The reference left the workspace (IK failed).
    #[error("LawError::Unreachable: {0}")]
    Unreachable(#[from] arm_model::IkError),
}

/// Any law a scenario can name.
#[derive(Debug, Clone)]
pub enum Law {
    /// 002 Method 1.
    Method1(Method1),
}

impl Law {
    /// The law a scenario's `[controller]` table describes, on the controller's nominal `arm`.
    /// `None` if the law's settings table is missing (the scenario validation reports that).
    pub fn from_config(c: &ControllerConfig, arm: &Arm) -> Option<Self> {
        match c.law {
            LawKind::Method1 => c
                .method1
                .as_ref()
                .map(|m| Self::Method1(Method1::new(arm.clone(), m.kp, m.kd, m.elbow))),
        }
    }

    /// One control step of length `dt` (s).
    pub fn step(&mut self, input: &LawInput, dt: f64) -> Result<LawOutput, LawError> {
        match self {
            Self::Method1(l) => l.step(input, dt),
        }
    }

    /// The law's name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Method1(_) => "method1",
        }
    }
}
