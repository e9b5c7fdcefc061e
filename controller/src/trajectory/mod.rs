//! References the laws track: the tip (Cartesian position, velocity, acceleration) or the
//! joints, at scenario time t. Sampling is allocation-free; the Matsuoka oscillator keeps
//! state, so sampling takes `&mut self`.

mod matsuoka;
mod microbox_ellipse;
mod reference;
mod suresh_circle;
mod xy_steps;

pub use matsuoka::Matsuoka;
pub use microbox_ellipse::MicroboxEllipse;
pub use reference::Reference;
pub use suresh_circle::SureshCircle;
pub use xy_steps::XySteps;

use arm_model::Vec2;
use scenarios::TrajectoryConfig;

/// The tip reference at one instant (m, m/s, m/s^2, frame A).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianRef {
    pub p: Vec2,
    pub v: Vec2,
    pub a: Vec2,
}

/// Any trajectory a scenario can name.
#[derive(Debug, Clone, PartialEq)]
pub enum Trajectory {
    /// 002 eq. (4.1).
    MicroboxEllipse(MicroboxEllipse),
    /// 002 Figs. 7-10.
    XySteps(XySteps),
    /// 001 eq. (10), errata 001-1.
    SureshCircle(SureshCircle),
    /// 001's Matsuoka oscillator (a joint reference).
    Matsuoka(Matsuoka),
}

impl Trajectory {
    /// The time trajectory a scenario describes; `None` for 000's guided circle, a path the
    /// user's force advances (its law reads it, not the cycle).
    pub fn from_config(c: &TrajectoryConfig) -> Option<Self> {
        Some(match c {
            TrajectoryConfig::MicroboxEllipse {
                center,
                semi_axes,
                hold_s,
            } => Self::MicroboxEllipse(MicroboxEllipse {
                center: Vec2::new(center[0], center[1]),
                semi_axes: Vec2::new(semi_axes[0], semi_axes[1]),
                hold_s: *hold_s,
            }),
            TrajectoryConfig::XySteps(s) => Self::XySteps(XySteps::from_config(s)),
            TrajectoryConfig::SureshCircle(s) => Self::SureshCircle(SureshCircle {
                center: Vec2::new(s.center[0], s.center[1]),
                radius: s.radius,
                omega: s.omega_rad_s,
            }),
            TrajectoryConfig::Matsuoka(m) => Self::Matsuoka(Matsuoka::from_config(m)),
            TrajectoryConfig::GuidedCircle(_) => return None,
        })
    }

    /// The reference at scenario time `t` (s).
    pub fn sample(&mut self, t: f64) -> Reference {
        match self {
            Self::MicroboxEllipse(e) => Reference::Cartesian(e.sample(t)),
            Self::XySteps(s) => Reference::Cartesian(s.sample(t)),
            Self::SureshCircle(c) => Reference::Cartesian(c.sample(t)),
            Self::Matsuoka(m) => Reference::Joint(m.sample(t)),
        }
    }

    /// Length of one whole trajectory (s).
    pub fn duration_s(&self) -> f64 {
        match self {
            Self::MicroboxEllipse(e) => e.duration_s(),
            Self::XySteps(s) => s.duration_s(),
            Self::SureshCircle(c) => c.duration_s(),
            Self::Matsuoka(m) => m.duration_s,
        }
    }
}
