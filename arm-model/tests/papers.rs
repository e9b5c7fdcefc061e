//! Checks against the numbers of SEEDS-SPEC: the 002 point-mass model (§3.1) and the
//! Micro-Box initial pose and step-test IK (§3.3).

mod common;

use arm_model::{Elbow, Vec2};

#[test]
fn microbox_mass_matrix_is_the_point_mass_model_of_002() {
    // SEEDS-SPEC §3.1, 002 eq. (4.4) corrected (erratum 002-2):
    // m11 = l2^2 m2 + 2 l1 l2 m2 cos th2 + l1^2 (m1 + m2), m12 = l2^2 m2 + l1 l2 m2 cos th2,
    // m22 = l2^2 m2; V = [-m2 l1 l2 s2 th2'^2 - 2 m2 l1 l2 s2 th1' th2', m2 l1 l2 s2 th1'^2] (4.5).
    let arm = common::arm(&common::microbox_params(0.0));
    let (l1, l2, m1, m2) = (0.12, 0.12, 0.1, 0.1);
    let mut rng = common::Rng::new(20);
    for _ in 0..500 {
        let q = rng.vec2(-4.0, 4.0);
        let dq = rng.vec2(-5.0, 5.0);
        let c2 = q[1].cos();
        let s2 = q[1].sin();
        let m11 = l2 * l2 * m2 + 2.0 * l1 * l2 * m2 * c2 + l1 * l1 * (m1 + m2);
        let m12 = l2 * l2 * m2 + l1 * l2 * m2 * c2;
        let m22 = l2 * l2 * m2;
        let m = arm.mass_matrix(q);
        assert!((m[(0, 0)] - m11).abs() < 1e-16);
        assert!((m[(0, 1)] - m12).abs() < 1e-16 && (m[(1, 0)] - m12).abs() < 1e-16);
        assert!((m[(1, 1)] - m22).abs() < 1e-16);
        let v = Vec2::new(
            -m2 * l1 * l2 * s2 * dq[1] * dq[1] - 2.0 * m2 * l1 * l2 * s2 * dq[0] * dq[1],
            m2 * l1 * l2 * s2 * dq[0] * dq[0],
        );
        assert!((arm.coriolis(q, dq) - v).norm() < 1e-15);
        assert_eq!(arm.gravity(q), Vec2::zeros());
    }
}

#[test]
fn microbox_initial_pose_forward_kinematics() {
    // SEEDS-SPEC §3.3: th1 = 0, th2 = 0.524 rad give FK = (0.22390, 0.06004).
    let arm = common::arm(&common::microbox_params(0.005));
    let p = arm.forward(Vec2::new(0.0, 0.524));
    assert!(
        (p[0] - 0.22390).abs() < 1e-5 && (p[1] - 0.06004).abs() < 1e-5,
        "{p}"
    );
}

#[test]
fn microbox_step_targets_inverse_kinematics() {
    // SEEDS-SPEC §3.3: the four XY step targets and their IK on the th2 > 0 branch.
    let arm = common::arm(&common::microbox_params(0.005));
    let cases = [
        ((0.1, 0.2), (0.7354, 0.7435)),
        ((-0.1, 0.2), (1.6627, 0.7435)),
        ((-0.1, -0.2), (-2.4062, 0.7435)),
        ((0.1, -0.2), (-1.4789, 0.7435)),
    ];
    for ((x, y), (q1, q2)) in cases {
        let q = arm
            .inverse(Vec2::new(x, y), Elbow::Positive)
            .expect("reachable target");
        assert!(
            (q[0] - q1).abs() < 1e-4 && (q[1] - q2).abs() < 1e-4,
            "target ({x}, {y}): got {q}, SEEDS-SPEC says ({q1}, {q2})"
        );
    }
    // The start (0.24, 0) is the fully stretched, singular pose: reachable, q = 0.
    let q0 = arm
        .inverse(Vec2::new(0.24, 0.0), Elbow::Positive)
        .expect("boundary");
    assert!(q0.norm() < 1e-6);
}

#[test]
fn suresh_corrected_circle_is_reachable_in_frame_a() {
    // SEEDS-SPEC §2.3: X = 0.05 + 0.033 sin t, Y = -0.35 - 0.033 cos t; the x-y axes are the
    // same in frames A and B, and q1_B = q1_A + pi/2. Desired start q_d(0) = (-0.0190, 0.6097)
    // in frame B.
    let arm = common::arm(&common::suresh_params(9.8, true));
    let q_a = arm
        .inverse(Vec2::new(0.05, -0.35 - 0.033), Elbow::Positive)
        .expect("reachable");
    let q_b = arm_model::frame_a_to_b(q_a);
    assert!(
        (q_b[0] + 0.0190).abs() < 1e-4 && (q_b[1] - 0.6097).abs() < 1e-4,
        "{q_b}"
    );
}
