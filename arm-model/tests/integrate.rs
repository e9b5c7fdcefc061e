//! Integrator tests: energy conservation of the undamped, unforced arm (with and without
//! gravity), convergence order, the energy balance with damping, and sub-stepping.

mod common;

use arm_model::{Arm, ArmState, Vec2};

fn energy(arm: &Arm, s: ArmState) -> f64 {
    arm.kinetic_energy(s.q, s.dq) + arm.potential_energy(s.q)
}

/// Max relative energy drift over `seconds` at 1 ms rows with 10 RK4 sub-steps.
fn drift(arm: &Arm, s0: ArmState, seconds: f64) -> f64 {
    let e0 = energy(arm, s0);
    // Scale: the energy range the motion can exchange (|E0| alone may be ~0 with gravity).
    let scale = arm
        .kinetic_energy(s0.q, s0.dq)
        .abs()
        .max(e0.abs())
        .max(1e-12);
    let mut s = s0;
    let mut worst: f64 = 0.0;
    let rows = (seconds / 1e-3).round() as u32;
    for _ in 0..rows {
        s = arm.integrate(s, Vec2::zeros(), 1e-3, 10);
        worst = worst.max((energy(arm, s) - e0).abs() / scale);
    }
    worst
}

#[test]
fn energy_is_conserved_without_damping_and_torque() {
    let cases = [
        ("microbox", common::microbox_params(0.0)),
        ("suresh, gravity", common::suresh_params(9.8, false)),
        ("suresh, no gravity", common::suresh_params(0.0, false)),
        ("general, gravity", {
            let mut p = common::general_params(9.81);
            p.link[0].damping = 0.0;
            p.link[1].damping = 0.0;
            p
        }),
    ];
    for (name, params) in cases {
        let arm = common::arm(&params);
        let s0 = ArmState {
            q: Vec2::new(0.3, 1.1),
            dq: Vec2::new(2.0, -3.0),
        };
        let d = drift(&arm, s0, 5.0);
        eprintln!("{name}: relative energy drift over 5 s = {d:e}");
        assert!(d < 1e-8, "{name}: relative energy drift {d:e} over 5 s");
    }
}

#[test]
fn damping_dissipates_exactly_the_damping_power() {
    // E(T) - E(0) = -integral of q'^T D q' dt (no torque); trapezoid on the 0.1 ms grid.
    let arm = common::arm(&common::suresh_params(9.8, true));
    let mut s = ArmState {
        q: Vec2::new(-0.4, 0.8),
        dq: Vec2::new(1.0, -2.0),
    };
    let e0 = energy(&arm, s);
    let dt = 1e-4;
    let mut dissipated = 0.0;
    let mut p_prev = s.dq.dot(&arm.damping(s.dq));
    for _ in 0..10_000 {
        s = arm.rk4_step(s, Vec2::zeros(), dt);
        let p = s.dq.dot(&arm.damping(s.dq));
        dissipated += 0.5 * (p + p_prev) * dt;
        p_prev = p;
    }
    let loss = e0 - energy(&arm, s);
    assert!(loss > 0.0);
    assert!(
        (loss - dissipated).abs() < 1e-6 * loss,
        "{loss} vs {dissipated}"
    );
}

#[test]
fn rk4_is_fourth_order() {
    // Halving the step cuts the one-second error by about 16.
    let arm = common::arm(&common::suresh_params(9.8, true));
    let s0 = ArmState {
        q: Vec2::new(0.2, 0.9),
        dq: Vec2::new(-1.0, 2.0),
    };
    let tau = Vec2::new(3.0, -0.5);
    let run = |n: u32| arm.integrate(s0, tau, 1.0, n);
    let reference = run(20_000);
    let e1 = (run(100).q - reference.q).norm();
    let e2 = (run(200).q - reference.q).norm();
    let ratio = e1 / e2;
    assert!(
        (12.0..20.0).contains(&ratio),
        "error ratio {ratio} (e1 {e1:e}, e2 {e2:e})"
    );
}

#[test]
fn integrate_is_n_rk4_steps_and_zero_substeps_means_one() {
    let arm = common::arm(&common::general_params(9.81));
    let s0 = ArmState {
        q: Vec2::new(0.1, -0.5),
        dq: Vec2::new(0.3, 0.2),
    };
    let tau = Vec2::new(1.0, 0.2);
    let mut manual = s0;
    for _ in 0..10 {
        manual = arm.rk4_step(manual, tau, 1e-4);
    }
    let sub = arm.integrate(s0, tau, 1e-3, 10);
    assert!((sub.q - manual.q).norm() < 1e-15 && (sub.dq - manual.dq).norm() < 1e-14);
    assert_eq!(arm.integrate(s0, tau, 1e-3, 0), arm.rk4_step(s0, tau, 1e-3));
}

#[test]
fn static_equilibrium_under_gravity_compensation_stays_put() {
    let arm = common::arm(&common::suresh_params(9.8, true));
    let s0 = ArmState {
        q: Vec2::new(-1.0, 0.6),
        dq: Vec2::zeros(),
    };
    let tau = arm.gravity(s0.q);
    let mut s = s0;
    for _ in 0..1000 {
        s = arm.integrate(s, tau, 1e-3, 10);
    }
    assert!((s.q - s0.q).norm() < 1e-12 && s.dq.norm() < 1e-12, "{s:?}");
}
