//! Dynamics tests: M symmetric positive definite, the Christoffel (passivity) property,
//! gravity as the gradient of the potential, forward/inverse dynamics consistency, M_x.

mod common;

use arm_model::{ArmState, Mat2, Vec2};
use common::{all_arms, Rng};

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut rng = Rng::new(10);
    for (name, arm) in all_arms() {
        for _ in 0..2000 {
            let m = arm.mass_matrix(rng.vec2(-10.0, 10.0));
            assert_eq!(m[(0, 1)], m[(1, 0)], "{name}: M not symmetric");
            // Sylvester: both leading principal minors > 0.
            assert!(
                m[(0, 0)] > 0.0 && m.determinant() > 0.0,
                "{name}: M not PD: {m}"
            );
        }
    }
}

#[test]
fn christoffel_property_qdot_mdot_minus_2c_qdot_is_zero() {
    // q'^T (Mdot - 2C) q' = 0  <=>  q'^T Mdot q' = 2 q'^T (C q')  (SEEDS-SPEC §0.2).
    let mut rng = Rng::new(11);
    let h = 1e-6;
    for (name, arm) in all_arms() {
        for _ in 0..500 {
            let q = rng.vec2(-3.2, 3.2);
            let dq = rng.vec2(-6.0, 6.0);
            let m_dot = (arm.mass_matrix(q + dq * h) - arm.mass_matrix(q - dq * h)) / (2.0 * h);
            let lhs = dq.dot(&(m_dot * dq));
            let rhs = 2.0 * dq.dot(&arm.coriolis(q, dq));
            let scale = 1.0 + lhs.abs() + rhs.abs();
            assert!((lhs - rhs).abs() < 1e-7 * scale, "{name}: {lhs} vs {rhs}");
        }
    }
}

#[test]
fn power_balance_de_dt_equals_qdot_tau_minus_damping() {
    // Along the true motion, dE/dt = q'^T (tau - D q') with E = T + V.
    let mut rng = Rng::new(12);
    let h = 1e-6;
    for (name, arm) in all_arms() {
        for _ in 0..100 {
            let s = ArmState {
                q: rng.vec2(-3.0, 3.0),
                dq: rng.vec2(-3.0, 3.0),
            };
            let tau = rng.vec2(-1.0, 1.0);
            let energy = |s: ArmState| arm.kinetic_energy(s.q, s.dq) + arm.potential_energy(s.q);
            let fwd = arm.rk4_step(s, tau, h);
            let back = arm.rk4_step(s, tau, -h);
            let de_dt = (energy(fwd) - energy(back)) / (2.0 * h);
            let power = s.dq.dot(&(tau - arm.damping(s.dq)));
            let scale = 1.0 + power.abs() + arm.kinetic_energy(s.q, s.dq);
            assert!(
                (de_dt - power).abs() < 1e-6 * scale,
                "{name}: dE/dt {de_dt} vs q'.(tau - D q') {power}"
            );
        }
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential_energy() {
    let mut rng = Rng::new(13);
    let h = 1e-6;
    for (name, arm) in all_arms() {
        for _ in 0..200 {
            let q = rng.vec2(-3.2, 3.2);
            let g = arm.gravity(q);
            for k in 0..2 {
                let mut e = Vec2::zeros();
                e[k] = h;
                let fd = (arm.potential_energy(q + e) - arm.potential_energy(q - e)) / (2.0 * h);
                assert!(
                    (fd - g[k]).abs() < 1e-7 * (1.0 + g[k].abs()),
                    "{name}: G{k}"
                );
            }
        }
    }
}

#[test]
fn gravity_of_suresh_arm_matches_hand_value() {
    // q = 0 (both links along +x): G1 = g (m1 a1 + m2 (l1 + a2)), G2 = g m2 a2.
    let arm = common::arm(&common::suresh_params(9.8, true));
    let g = arm.gravity(Vec2::zeros());
    let g1 = 9.8 * (2.8 * 0.15 + 1.18 * (0.3 + 0.05));
    let g2 = 9.8 * 1.18 * 0.05;
    assert!(
        (g[0] - g1).abs() < 1e-12 && (g[1] - g2).abs() < 1e-12,
        "{g}"
    );
    // Links pointing straight up: no gravity torque.
    let up = arm.gravity(Vec2::new(std::f64::consts::FRAC_PI_2, 0.0));
    assert!(up.norm() < 1e-12);
}

#[test]
fn inverse_dynamics_undoes_forward_dynamics() {
    let mut rng = Rng::new(14);
    for (name, arm) in all_arms() {
        for _ in 0..1000 {
            let q = rng.vec2(-3.2, 3.2);
            let dq = rng.vec2(-5.0, 5.0);
            let tau = rng.vec2(-20.0, 20.0);
            let ddq = arm.forward_dynamics(q, dq, tau);
            let back = arm.inverse_dynamics(q, dq, ddq);
            assert!(
                (back - tau).norm() < 1e-9 * (1.0 + tau.norm()),
                "{name}: {back} vs {tau}"
            );
        }
    }
}

#[test]
fn forward_dynamics_at_rest_without_torque_is_free_fall_of_gravity() {
    let arm = common::arm(&common::suresh_params(9.8, true));
    let q = Vec2::new(0.3, -0.7);
    let ddq = arm.forward_dynamics(q, Vec2::zeros(), Vec2::zeros());
    let expected = arm.mass_matrix(q).try_inverse().expect("M invertible") * -arm.gravity(q);
    assert!((ddq - expected).norm() < 1e-12);
}

#[test]
fn kinetic_energy_of_point_masses_is_half_m_v_squared() {
    // Microbox point masses: T = 1/2 m1 |v_elbow|^2 + 1/2 m2 |v_tip|^2.
    let arm = common::arm(&common::microbox_params(0.0));
    let mut rng = Rng::new(15);
    for _ in 0..100 {
        let q = rng.vec2(-3.0, 3.0);
        let dq = rng.vec2(-3.0, 3.0);
        let l1 = 0.12;
        let v_elbow = Vec2::new(-l1 * q[0].sin(), l1 * q[0].cos()) * dq[0];
        let v_tip = arm.tip_velocity(q, dq);
        let t = 0.5 * 0.1 * v_elbow.norm_squared() + 0.5 * 0.1 * v_tip.norm_squared();
        assert!((arm.kinetic_energy(q, dq) - t).abs() < 1e-15);
    }
}

#[test]
fn cartesian_mass_matrix_satisfies_jt_mx_j_equals_m() {
    let mut rng = Rng::new(16);
    for (name, arm) in all_arms() {
        for _ in 0..500 {
            let q = Vec2::new(rng.uniform(-3.0, 3.0), rng.uniform(0.2, 2.9));
            let mx = arm.cartesian_mass_matrix(q).expect("regular pose");
            let j = arm.jacobian(q);
            let m: Mat2 = j.transpose() * mx * j;
            assert!((m - arm.mass_matrix(q)).norm() < 1e-10, "{name}");
            assert!(
                mx[(0, 0)] > 0.0 && mx.determinant() > 0.0,
                "{name}: M_x not PD"
            );
        }
        assert!(
            arm.cartesian_mass_matrix(Vec2::new(0.4, 0.0)).is_none(),
            "{name}: stretched"
        );
        assert!(
            arm.cartesian_mass_matrix(Vec2::new(0.4, std::f64::consts::PI))
                .is_none(),
            "{name}: folded"
        );
    }
}

#[test]
fn microbox_cartesian_mass_eigenvalues_along_the_task_ellipse() {
    // SEEDS-SPEC §3.1: along the 002 ellipse (eq. 4.1) M_x has eigenvalues in [0.100, 0.872] kg.
    let arm = common::arm(&common::microbox_params(0.0));
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for k in 0..=2000 {
        let phi = 2.0 * std::f64::consts::PI * f64::from(k) / 2000.0;
        let p = Vec2::new(0.044 * phi.cos() + 0.18, 0.06 * phi.sin() + 0.06);
        let q = arm
            .inverse(p, arm_model::Elbow::Positive)
            .expect("ellipse is reachable");
        let eig = arm
            .cartesian_mass_matrix(q)
            .expect("no singularity")
            .symmetric_eigenvalues();
        lo = lo.min(eig.min());
        hi = hi.max(eig.max());
    }
    assert!(
        (lo - 0.100).abs() < 1e-3 && (hi - 0.872).abs() < 1e-3,
        "[{lo}, {hi}]"
    );
}
