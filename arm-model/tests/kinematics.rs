//! Kinematics tests: FK/IK round trips on both branches, unreachable targets, Jacobian and
//! its derivative against finite differences.

mod common;

use arm_model::{Elbow, IkError, Vec2};
use common::{all_arms, Rng};

#[test]
fn fk_ik_round_trip_both_branches_all_quadrants() {
    let mut rng = Rng::new(1);
    for (name, arm) in all_arms() {
        let (r_min, r_max) = arm.reach();
        let mut quadrants = [0usize; 4];
        for _ in 0..4000 {
            // Random reachable point: radius strictly inside the annulus, any angle.
            let r = rng.uniform(r_min + 1e-6 * r_max, r_max * (1.0 - 1e-6));
            let phi = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
            let p = Vec2::new(r * phi.cos(), r * phi.sin());
            quadrants[usize::from(p[0] < 0.0) * 2 + usize::from(p[1] < 0.0)] += 1;
            for elbow in [Elbow::Positive, Elbow::Negative] {
                let q = arm
                    .inverse(p, elbow)
                    .unwrap_or_else(|e| panic!("{name}: IK of reachable {p:?} failed: {e}"));
                let err = (arm.forward(q) - p).norm();
                assert!(err < 1e-12, "{name} {elbow:?}: |FK(IK(p)) - p| = {err:e}");
                assert_eq!(
                    Elbow::of(q[1]),
                    elbow,
                    "{name}: IK returned the wrong branch"
                );
                assert!(q[0] > -std::f64::consts::PI && q[0] <= std::f64::consts::PI);
            }
        }
        assert!(quadrants.iter().all(|&n| n > 500), "{quadrants:?}");
    }
}

#[test]
fn ik_of_fk_recovers_the_joint_angles() {
    let mut rng = Rng::new(2);
    for (name, arm) in all_arms() {
        for _ in 0..2000 {
            let q1 = rng.uniform(-3.1, 3.1);
            let q2 = rng.uniform(0.05, 3.09)
                * if rng.uniform(0.0, 1.0) < 0.5 {
                    -1.0
                } else {
                    1.0
                };
            let q = Vec2::new(q1, q2);
            let back = arm
                .inverse(arm.forward(q), Elbow::of(q2))
                .expect("reachable");
            assert!(
                (back - q).norm() < 1e-9,
                "{name}: q {q:?} -> IK(FK(q)) {back:?}"
            );
        }
    }
}

#[test]
fn ik_unreachable_points_are_errors() {
    for (name, arm) in all_arms() {
        let (r_min, r_max) = arm.reach();
        let outside = Vec2::new(0.0, -r_max * 1.001);
        match arm.inverse(outside, Elbow::Positive) {
            Err(IkError::Unreachable { r, r_max: rm, .. }) => {
                assert!((r - r_max * 1.001).abs() < 1e-12 && rm == r_max, "{name}")
            }
            other => panic!("{name}: expected Unreachable, got {other:?}"),
        }
        if r_min > 0.0 {
            let inside = Vec2::new(r_min * 0.5, 0.0);
            assert!(
                matches!(
                    arm.inverse(inside, Elbow::Negative),
                    Err(IkError::Unreachable { .. })
                ),
                "{name}: point inside the inner hole accepted"
            );
        }
        assert_eq!(
            arm.inverse(Vec2::new(f64::NAN, 0.1), Elbow::Positive),
            Err(IkError::NonFinite)
        );
        assert_eq!(
            arm.inverse(Vec2::new(0.1, f64::INFINITY), Elbow::Positive),
            Err(IkError::NonFinite)
        );
    }
}

#[test]
fn ik_accepts_the_reach_boundary() {
    for (name, arm) in all_arms() {
        let (_, r_max) = arm.reach();
        let q = arm
            .inverse(Vec2::new(r_max, 0.0), Elbow::Positive)
            .unwrap_or_else(|e| panic!("{name}: stretched pose rejected: {e}"));
        assert!(q.norm() < 1e-6, "{name}: stretched pose gave {q:?}");
    }
}

#[test]
fn reach_is_the_annulus() {
    let arm = common::arm(&common::general_params(0.0));
    let (lo, hi) = arm.reach();
    assert!((lo - 0.20).abs() < 1e-15 && (hi - 0.70).abs() < 1e-15);
}

#[test]
fn jacobian_matches_central_differences_of_forward() {
    let mut rng = Rng::new(3);
    let h = 1e-6;
    for (name, arm) in all_arms() {
        for _ in 0..200 {
            let q = rng.vec2(-3.2, 3.2);
            let j = arm.jacobian(q);
            for k in 0..2 {
                let mut e = Vec2::zeros();
                e[k] = h;
                let col = (arm.forward(q + e) - arm.forward(q - e)) / (2.0 * h);
                let err = (j.column(k) - col).norm();
                assert!(err < 1e-8, "{name}: J column {k} off by {err:e} at {q:?}");
            }
            let det = j.determinant();
            let l1l2 = arm.params().link[0].length * arm.params().link[1].length;
            assert!((det - l1l2 * q[1].sin()).abs() < 1e-14, "{name}: det J");
        }
    }
}

#[test]
fn jacobian_dot_matches_differences_of_jacobian_along_dq() {
    let mut rng = Rng::new(4);
    let h = 1e-6;
    for (name, arm) in all_arms() {
        for _ in 0..200 {
            let q = rng.vec2(-3.2, 3.2);
            let dq = rng.vec2(-5.0, 5.0);
            let fd = (arm.jacobian(q + dq * h) - arm.jacobian(q - dq * h)) / (2.0 * h);
            let err = (arm.jacobian_dot(q, dq) - fd).norm();
            assert!(err < 1e-7, "{name}: Jdot off by {err:e}");
        }
    }
}

#[test]
fn tip_velocity_matches_differences_of_forward() {
    let mut rng = Rng::new(5);
    let h = 1e-6;
    for (name, arm) in all_arms() {
        let q = rng.vec2(-3.0, 3.0);
        let dq = rng.vec2(-4.0, 4.0);
        let fd = (arm.forward(q + dq * h) - arm.forward(q - dq * h)) / (2.0 * h);
        assert!((arm.tip_velocity(q, dq) - fd).norm() < 1e-8, "{name}");
    }
}
