//! The time-based face of 000's guided circle: the path P(s) is advanced by the user's force
//! inside the law (laws/reedman), not by time, so as a trajectory it only says where the
//! path starts (held at rest), for the start-up reachability check and braking telemetry.

use super::CartesianRef;
use arm_model::Vec2;
use scenarios::GuidedCircleConfig;

/// The guided circle's start point, at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidedCircleStart {
    /// P(0) (m).
    pub start: Vec2,
}

impl GuidedCircleStart {
    /// The start point of `c`.
    pub fn new(c: &GuidedCircleConfig) -> Self {
        let (s, co) = c.start_angle.sin_cos();
        Self {
            start: Vec2::new(c.center[0] + c.radius * co, c.center[1] + c.radius * s),
        }
    }

    /// The start point at rest, at any time.
    pub fn sample(&self, _t: f64) -> CartesianRef {
        CartesianRef {
            p: self.start,
            v: Vec2::zeros(),
            a: Vec2::zeros(),
        }
    }

    /// A guided run has no length in time: the scenario's `timing.duration_s` (required by
    /// validation) sets it; this fallback is one minute.
    pub fn duration_s(&self) -> f64 {
        60.0
    }
}
