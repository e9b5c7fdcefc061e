//! The nominal model terms the computed-torque laws of paper 001 cancel:
//! N(q, q') = C(q, q') q' + F(q') + G(q) (001 eq. (2), corrected per 001-6), with the arm
//! file's viscous damping b_n counted once (001 eq. (4), errata 001-12) and F(q') = V q'
//! (001 eq. (6)).

use arm_model::{Arm, Vec2};

/// N(q, q') = C(q, q') q' + b q' + V q' + G(q).
pub fn n_vector(arm: &Arm, q: Vec2, dq: Vec2, viscous: Vec2) -> Vec2 {
    arm.coriolis(q, dq) + arm.damping(dq) + viscous.component_mul(&dq) + arm.gravity(q)
}
