//! Frame B (paper 001) <-> frame A conversion: kinematics and gravity agree after conversion.

mod common;

use arm_model::{frame_a_to_b, frame_b_to_a, Vec2};

#[test]
fn frame_b_forward_kinematics_equals_frame_a_of_converted_angles() {
    let arm = common::arm(&common::suresh_params(9.8, true));
    let (l1, l2) = (0.3, 0.1);
    let mut rng = common::Rng::new(30);
    for _ in 0..1000 {
        let q_b = rng.vec2(-4.0, 4.0);
        let (q1, q2) = (q_b[0], q_b[1]);
        // SEEDS-SPEC §0.1 frame B: x = l1 sin q1 + l2 sin(q1+q2), y = -l1 cos q1 - l2 cos(q1+q2).
        let p_b = Vec2::new(
            l1 * q1.sin() + l2 * (q1 + q2).sin(),
            -l1 * q1.cos() - l2 * (q1 + q2).cos(),
        );
        let p_a = arm.forward(frame_b_to_a(q_b));
        assert!((p_a - p_b).norm() < 1e-15, "{p_a} vs {p_b}");
    }
}

#[test]
fn frame_b_gravity_equals_frame_a_gravity_of_converted_angles() {
    let arm = common::arm(&common::suresh_params(9.8, true));
    let (g, m1, m2, a1, a2, l1) = (9.8, 2.8, 1.18, 0.15, 0.05, 0.3);
    let mut rng = common::Rng::new(31);
    for _ in 0..1000 {
        let q_b = rng.vec2(-4.0, 4.0);
        let (q1, q2) = (q_b[0], q_b[1]);
        // SEEDS-SPEC §0.2 frame B (= 001 eq. (5)):
        // G1 = g (m1 a1 + m2 l1) sin q1 + m2 g a2 sin(q1+q2), G2 = m2 g a2 sin(q1+q2).
        let g_b = Vec2::new(
            g * (m1 * a1 + m2 * l1) * q1.sin() + m2 * g * a2 * (q1 + q2).sin(),
            m2 * g * a2 * (q1 + q2).sin(),
        );
        let g_a = arm.gravity(frame_b_to_a(q_b));
        assert!((g_a - g_b).norm() < 1e-13, "{g_a} vs {g_b}");
    }
}

#[test]
fn conversions_are_inverse_and_shift_only_q1() {
    let q = Vec2::new(0.45, 0.25); // 001 Table 1 initial angles (frame B)
    let a = frame_b_to_a(q);
    assert!((a[0] - (0.45 - std::f64::consts::FRAC_PI_2)).abs() < 1e-16 && a[1] == 0.25);
    assert!((frame_a_to_b(a) - q).norm() < 1e-16);
    // Hanging straight down: frame B q1 = 0 is frame A q1 = -pi/2.
    assert!((frame_b_to_a(Vec2::zeros())[0] + std::f64::consts::FRAC_PI_2).abs() < 1e-16);
}
