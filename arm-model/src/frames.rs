//! Frame B <-> frame A joint-angle conversion (SEEDS-SPEC §0.1), the one place where
//! paper 001's angles (q1 from the downward vertical) are converted.
//!
//! Frame B measures q1 from the downward vertical (-y), frame A from +x; both measure
//! counter-clockwise and share the same x-y axes, so Cartesian points, q2, all joint rates,
//! accelerations and torques are identical in both frames: only q1 is offset,
//! q1_A = q1_B - pi/2.

use std::f64::consts::FRAC_PI_2;

use crate::Vec2;

/// Frame-B joint angles (paper 001, Suresh et al.) to frame A. SEEDS-SPEC §0.1: q1_A = q1_B - pi/2.
pub fn frame_b_to_a(q: Vec2) -> Vec2 {
    Vec2::new(q[0] - FRAC_PI_2, q[1])
}

/// Frame-A joint angles to frame B (paper 001). SEEDS-SPEC §0.1/§0.3: q1_B = q1_A + pi/2.
pub fn frame_a_to_b(q: Vec2) -> Vec2 {
    Vec2::new(q[0] + FRAC_PI_2, q[1])
}
