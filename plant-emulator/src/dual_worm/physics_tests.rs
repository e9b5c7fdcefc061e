//! Properties the dual-worm physics must show (short horizons): self-locking under any handle
//! force with the motors unpowered, the backlash gap of the single worm and its absence with
//! two worms, the wheel moving only where both worms let it, steady sliding obeying the
//! paper's eq. (11), and the static compliance calibration.

use super::arm::{DriveKind, DualWormArm};
use super::config::DualWormPlantConfig;
use super::joint::WormJoint;
use super::mesh::Mesh;
use arm_model::{ArmParams, Elbow, Vec2};

/// The rig of the shipped scenario `reedman-pointer` (one source for the numbers).
pub(crate) fn plant_cfg() -> DualWormPlantConfig {
    super::rig_config(&scenarios::Scenario::builtin("reedman-pointer").unwrap())
        .unwrap()
        .dual_worm
        .unwrap()
}

pub(crate) fn reedman_arm() -> ArmParams {
    ArmParams::from_toml_str(scenarios::builtin_arm("reedman").unwrap(), "reedman").unwrap()
}

fn mesh() -> Mesh {
    let c = plant_cfg();
    Mesh {
        stiffness: c.mesh_stiffness,
        damping: c.mesh_damping,
        half_gap: 0.5 * c.backlash_deg.to_radians(),
    }
}

fn run(j: &mut WormJoint, tau_link: f64, seconds: f64) {
    let dt = 2e-5;
    for _ in 0..(seconds / dt) as usize {
        j.step(tau_link, dt);
    }
}

#[test]
fn unpowered_worms_hold_any_wheel_load() {
    // 50 N at the handle, 0.8 m out: 40 N m on the wheel, either way.
    let c = plant_cfg();
    let mut j = WormJoint::dual(&c.joint, mesh(), &c.motor, 0.3);
    let worms = [j.worm_state(0).angle, j.worm_state(1).angle];
    for tau in [40.0, -40.0, 40.0] {
        run(&mut j, tau, 0.15);
        assert_eq!(
            j.worm_state(0).angle,
            worms[0],
            "alpha was back-driven at {tau} N m"
        );
        assert_eq!(
            j.worm_state(1).angle,
            worms[1],
            "beta was back-driven at {tau} N m"
        );
        // Only the contact deflects: 40 N m / 1.25e5 N m/rad = 3.2e-4 rad.
        assert!((j.theta - 0.3).abs() < 4.0e-4, "{}", j.theta - 0.3);
    }
}

#[test]
fn a_single_worm_lets_the_wheel_cross_its_backlash_two_worms_do_not() {
    let c = plant_cfg();
    let b = c.backlash_deg.to_radians();
    let mut single = WormJoint::single(&c.joint, mesh(), &c.motor, 0.0);
    let mut dual = WormJoint::dual(&c.joint, mesh(), &c.motor, 0.0);
    for j in [&mut single, &mut dual] {
        run(j, 2.0, 0.3);
    }
    let (s_plus, d_plus) = (single.theta, dual.theta);
    for j in [&mut single, &mut dual] {
        run(j, -2.0, 0.3);
    }
    let s_travel = s_plus - single.theta;
    let d_travel = d_plus - dual.theta;
    let elastic = 2.0 * 2.0 / c.mesh_stiffness;
    assert!(
        (s_travel - b - elastic).abs() < 0.05 * b,
        "single worm travel {s_travel} vs backlash {b}"
    );
    assert!(
        d_travel < elastic * 1.1,
        "dual worm travel {d_travel}, elastic {elastic}"
    );
}

#[test]
fn the_wheel_moves_only_where_both_worms_let_it() {
    let c = plant_cfg();
    // Alpha pushes +, beta is unpowered: beta blocks, the wheel stays (elastic only).
    let mut j = WormJoint::dual(&c.joint, mesh(), &c.motor, 0.0);
    j.set_motor_torque(0, 0.3);
    run(&mut j, 0.0, 0.3);
    // Only beta's contact deflects under alpha's push.
    let push = j.mesh_torques()[0];
    assert!(push > 1.0, "{push}");
    assert!(
        j.theta.abs() < 1.05 * push / c.mesh_stiffness,
        "alpha pushed the wheel past a locked beta: {} (push {push} N m)",
        j.theta
    );
    assert_eq!(
        j.worm_state(1).angle,
        WormJoint::dual(&c.joint, mesh(), &c.motor, 0.0)
            .worm_state(1)
            .angle
    );

    // Beta unwinds (+) while the user pushes +: the wheel follows beta.
    let mut j = WormJoint::dual(&c.joint, mesh(), &c.motor, 0.0);
    j.set_motor_torque(1, 0.5);
    run(&mut j, 5.0, 0.3);
    assert!(
        j.theta > 1e-3,
        "the wheel did not follow the unwinding beta: {}",
        j.theta
    );
    // It may travel on until the locked alpha's other flank stops it (alpha's own backlash),
    // never further than the contact deflection beyond the worms' common gap.
    let (_, upper) = j.bounds();
    let pen = j.mesh_torques().iter().fold(0.0f64, |m, t| m.max(t.abs())) / c.mesh_stiffness;
    assert!(
        j.theta <= upper + 1.05 * pen,
        "wheel {} beyond the worms' gap {upper} + {pen}",
        j.theta
    );

    // Beta unwinds (+) while the user pulls -: the unpowered alpha holds the wheel against
    // the pull (beta just separates from the wheel).
    let mut j = WormJoint::dual(&c.joint, mesh(), &c.motor, 0.0);
    let alpha = j.worm_state(0).angle;
    let beta0 = j.worm_state(1).at_wheel();
    j.set_motor_torque(1, 0.5);
    run(&mut j, -5.0, 0.01);
    j.unpower();
    run(&mut j, -5.0, 0.02);
    assert_eq!(j.worm_state(0).angle, alpha);
    assert!(
        j.worm_state(1).at_wheel() - beta0 > 1e-4,
        "beta did not unwind"
    );
    assert!(
        j.theta > -1.05 * 5.0 / c.mesh_stiffness && j.theta < 1e-6,
        "{}",
        j.theta
    );
}

#[test]
fn steady_sliding_obeys_the_papers_decoupled_model() {
    // beta-unwinding (000 Sec. 3): alpha follows with a constant torque, beta leads, the user
    // pushes +. Eq. (11) in steady state: (C + C_r) th' = B11 tau_ma + B12 tau_mb + tau_act.
    let c = plant_cfg();
    let t = &c.joint;
    let (tau_a, tau_b, tau_act) = (0.1, 0.1945, 6.0);
    let g = t.lead_angle;
    let da = (g + t.mu_dynamic[0].atan()).tan();
    let db = (g - t.mu_dynamic[1].atan()).tan();
    let k = |r: f64| (t.r_theta / r).powi(2) / g.tan();
    let c_eff = t.c_theta + t.c_worm[0] * k(t.r_worm[0]) / da + t.c_worm[1] * k(t.r_worm[1]) / db;
    let (b11, b12) = (
        t.r_theta / (da * t.r_worm[0]),
        t.r_theta / (db * t.r_worm[1]),
    );
    let predicted = (b11 * tau_a + b12 * tau_b + tau_act) / c_eff;
    assert!(predicted > 0.005 && predicted < 0.1, "{predicted}");
    let mut j = WormJoint::dual(&c.joint, mesh(), &c.motor, 0.0);
    // Preload, break beta loose, then hold the torques until the slow (about 3.5 s,
    // Jeff / (C + C_r)) approach to the sliding equilibrium has settled.
    j.set_motor_torque(0, tau_a);
    run(&mut j, 0.0, 0.2);
    j.set_motor_torque(1, 0.3);
    run(&mut j, tau_act, 0.05);
    j.set_motor_torque(1, tau_b);
    run(&mut j, tau_act, 12.0);
    let start = j.theta;
    run(&mut j, tau_act, 1.0);
    let measured = (j.theta - start) / 1.0;
    assert!(
        (measured / predicted - 1.0).abs() < 0.1,
        "measured {measured} rad/s, eq. (11) {predicted}"
    );
}

fn settle(arm: &mut DualWormArm, f: Vec2) -> Vec2 {
    arm.set_handle_force(f);
    for _ in 0..600 {
        arm.step(1e-3);
    }
    arm.truth().tip
}

#[test]
fn the_static_compliance_test_holds_in_the_calibration_pose() {
    let params = reedman_arm();
    let a = arm_model::Arm::new(&params);
    let q0 = a.inverse(Vec2::new(0.60, 0.15), Elbow::Positive).unwrap();
    let mut arm = DualWormArm::new(&params, &plant_cfg(), DriveKind::DualWorm, [q0[0], q0[1]]);
    let p0 = settle(&mut arm, Vec2::zeros());
    let dy = settle(&mut arm, Vec2::new(0.0, 10.0)) - p0;
    let p1 = settle(&mut arm, Vec2::zeros());
    let dx = settle(&mut arm, Vec2::new(10.0, 0.0)) - p1;
    // 000 Sec. 7: about 1.15 mm in y per 10 N in y, about 0.1 mm in x per 10 N in x.
    assert!(
        (dy[1] * 1e3 - 1.15).abs() < 0.06,
        "y deflection {} mm",
        dy[1] * 1e3
    );
    assert!(
        (dx[0] * 1e3 - 0.10).abs() < 0.01,
        "x deflection {} mm",
        dx[0] * 1e3
    );
}

#[test]
fn fifty_newtons_on_an_unpowered_arm_moves_no_worm() {
    let params = reedman_arm();
    let a = arm_model::Arm::new(&params);
    let q0 = a.inverse(Vec2::new(0.60, 0.15), Elbow::Positive).unwrap();
    for kind in [DriveKind::DualWorm, DriveKind::SingleWorm] {
        let mut arm = DualWormArm::new(&params, &plant_cfg(), kind, [q0[0], q0[1]]);
        let worms: Vec<f64> = (0..2)
            .flat_map(|n| (0..2).map(move |w| (n, w)))
            .map(|(n, w)| arm.joint(n).worm_state(w).angle)
            .collect();
        for dir in [
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(-0.6, -0.8),
        ] {
            let tip = settle(&mut arm, dir * 50.0);
            let after: Vec<f64> = (0..2)
                .flat_map(|n| (0..2).map(move |w| (n, w)))
                .map(|(n, w)| arm.joint(n).worm_state(w).angle)
                .collect();
            assert_eq!(
                worms, after,
                "{kind:?}: a worm turned under 50 N along {dir:?}"
            );
            // Beyond compliance (about 0.115 mm/N at most) and backlash nothing moved.
            let rest = a.forward(q0);
            assert!(
                (tip - rest).norm() < 50.0 * 0.13e-3 + 2e-3,
                "{kind:?}: {:?}",
                tip - rest
            );
        }
    }
}
