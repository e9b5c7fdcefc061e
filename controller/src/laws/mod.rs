//! Control laws: plain `step` code (no IPC, no clock, no allocation). Each law takes the
//! measured joint state and the reference (Cartesian or joint) and returns joint torques.

mod ct_pd;
mod ct_pid;
mod method1;
mod method2;
mod method3;
mod nominal;
pub mod reedman;
mod wob;

pub use ct_pd::CtPd;
pub use ct_pid::{CtPid, KnownDisturbance};
pub use method1::Method1;
pub use method2::{CartesianCommand, Method2};
pub use method3::Method3;
pub use nominal::{n_vector, smooth_sign};
pub use wob::WorkspaceObserver;

use crate::trajectory::Reference;
use arm_model::{Arm, Elbow, Vec2};
use scenarios::{ControllerConfig, LawKind};

/// What a law sees each cycle.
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
    /// A Cartesian law at a singular pose (q2 = 0 or pi): M_x = J^-T M J^-1 does not exist.
    #[error("LawError::Singular: the Cartesian mass matrix does not exist at q2 = {q2} rad (stretched or folded arm)")]
    Singular { q2: f64 },
}

/// The joint reference shown in telemetry for a Cartesian law: IK of the tip reference on the
/// positive branch, or the measured angles where the IK fails.
fn q_ref_for_telemetry(arm: &Arm, r: &Reference, q: Vec2) -> Vec2 {
    r.joint(arm, Elbow::of(q[1])).map(|j| j.q).unwrap_or(q)
}

/// Any law a scenario can name.
#[derive(Debug, Clone)]
pub enum Law {
    /// 002 Method 1.
    Method1(Method1),
    /// 002 Method 2.
    Method2(Method2),
    /// 002 Method 3.
    Method3(Method3),
    /// 001 eq. (13).
    CtPid(CtPid),
    /// 001's PD on the Matsuoka oscillator.
    CtPd(CtPd),
    /// 000's guided motion on the dual-worm arm. It needs the whole sensor frame (gauges,
    /// currents, handle): the cycle runs it through `reedman::step_on_frame`, not `step`.
    ReedmanGuided(Box<reedman::ReedmanGuided>),
}

impl Law {
    /// The law a scenario's `[controller]` table describes, on the controller's nominal `arm`.
    /// `None` if the law's settings table is missing (the scenario validation reports that).
    pub fn from_config(c: &ControllerConfig, arm: &Arm) -> Option<Self> {
        let v2 = |v: [f64; 2]| Vec2::new(v[0], v[1]);
        match c.law {
            LawKind::Method1 => c.method1.as_ref().map(|m| {
                let mut law = Method1::new(arm.clone(), m.kp, m.kd, m.elbow);
                law.nominal_inertia = m.nominal_inertia.map(v2);
                Self::Method1(law)
            }),
            LawKind::Method2 => c.method2.as_ref().map(|m| {
                let mut law = Method2::new(arm.clone(), m.kp, m.kd, m.form);
                law.rotor_inertia = v2(m.rotor_inertia);
                Self::Method2(law)
            }),
            LawKind::Method3 => c.method3.as_ref().map(|m| {
                let mut law = Method3::new(
                    arm.clone(),
                    m.kp,
                    m.kd,
                    m.form,
                    m.g_wob,
                    m.nominal_mass,
                    m.observer,
                );
                law.set_rotor_inertia(v2(m.rotor_inertia));
                Self::Method3(law)
            }),
            LawKind::CtPid => c.ct_pid.as_ref().map(|m| {
                Self::CtPid(CtPid::new(
                    arm.clone(),
                    m.kp,
                    m.kv,
                    m.ki,
                    m.elbow,
                    v2(m.viscous_friction),
                    m.cancel_disturbance
                        .as_ref()
                        .map(KnownDisturbance::from_config),
                ))
            }),
            LawKind::CtPdMatsuoka => c.ct_pd_matsuoka.as_ref().map(|m| {
                Self::CtPd(CtPd::new(
                    arm.clone(),
                    m.k,
                    m.b,
                    m.elbow,
                    v2(m.viscous_friction),
                ))
            }),
            // It needs the path too: see `Law::from_scenario`.
            LawKind::ReedmanGuided => None,
        }
    }

    /// The law a whole scenario describes: as [`Law::from_config`], and also the laws that
    /// need more than `[controller]` (000's guided motion needs its path). `None` if a table is
    /// missing or the guided path is out of reach (validation reports both first).
    pub fn from_scenario(s: &scenarios::Scenario, arm: &Arm) -> Option<Self> {
        match s.controller.law {
            LawKind::ReedmanGuided => reedman::ReedmanGuided::from_scenario(s, arm)?
                .ok()
                .map(|l| Self::ReedmanGuided(Box::new(l))),
            _ => Self::from_config(&s.controller, arm),
        }
    }

    /// One control step of length `dt` (s).
    pub fn step(&mut self, input: &LawInput, dt: f64) -> Result<LawOutput, LawError> {
        match self {
            Self::Method1(l) => l.step(input, dt),
            Self::Method2(l) => l.step(input, dt),
            Self::Method3(l) => l.step(input, dt),
            Self::CtPid(l) => l.step(input, dt),
            Self::CtPd(l) => l.step(input, dt),
            // Never reached: the cycle steps this law on the whole frame. Commands nothing.
            Self::ReedmanGuided(_) => Ok(LawOutput {
                tau: Vec2::zeros(),
                q_ref: input.q,
            }),
        }
    }

    /// The law's name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Method1(_) => "method1",
            Self::Method2(_) => "method2",
            Self::Method3(_) => "method3",
            Self::CtPid(_) => "ct_pid",
            Self::CtPd(_) => "ct_pd_matsuoka",
            Self::ReedmanGuided(_) => "reedman_guided",
        }
    }

    /// The law's name with its variant, for reports (e.g. "method3(cartesian_mass WOB, printed)").
    pub fn describe(&self) -> String {
        match self {
            Self::Method1(l) => match l.nominal_inertia {
                Some(j) => format!(
                    "method1(independent joints, J_n = [{}, {}] kg m^2)",
                    j[0], j[1]
                ),
                None => "method1(computed torque on the nominal model)".to_string(),
            },
            Self::Method2(l) => format!("method2({:?})", l.form).to_lowercase(),
            Self::Method3(l) => {
                format!("method3({:?} core, {:?} WOB)", l.core_form(), l.wob.nominal).to_lowercase()
            }
            Self::CtPid(l) => format!(
                "ct_pid({})",
                if l.cancels_disturbance() {
                    "tau_d in the law"
                } else {
                    "nominal model, tau_d in the plant only"
                }
            ),
            Self::CtPd(_) => "ct_pd_matsuoka".to_string(),
            Self::ReedmanGuided(_) => {
                "reedman_guided(000 eqs. (1), (2), (14)-(21), pointer)".to_string()
            }
        }
    }
}
