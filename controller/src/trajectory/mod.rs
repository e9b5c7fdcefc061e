//! References the laws track: Cartesian position, velocity and acceleration of the tip at t.

mod microbox_ellipse;

pub use microbox_ellipse::MicroboxEllipse;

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
}

impl Trajectory {
    /// The trajectory a scenario describes.
    pub fn from_config(c: &TrajectoryConfig) -> Self {
        match c {
            TrajectoryConfig::MicroboxEllipse {
                center,
                semi_axes,
                hold_s,
            } => Self::MicroboxEllipse(MicroboxEllipse {
                center: Vec2::new(center[0], center[1]),
                semi_axes: Vec2::new(semi_axes[0], semi_axes[1]),
                hold_s: *hold_s,
            }),
        }
    }

    /// The reference at scenario time `t` (s).
    pub fn sample(&self, t: f64) -> CartesianRef {
        match self {
            Self::MicroboxEllipse(e) => e.sample(t),
        }
    }

    /// Length of one whole trajectory (s).
    pub fn duration_s(&self) -> f64 {
        match self {
            Self::MicroboxEllipse(e) => e.duration_s(),
        }
    }
}
