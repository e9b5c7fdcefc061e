//! Tests of 000's guided law on an ideal arm that is always where the law wants it.

use super::*;
use scenarios::Scenario;

fn law() -> (ReedmanGuided, Arm) {
    let s = Scenario::builtin("reedman-pointer").unwrap();
    let arm = Arm::new(&s.arm);
    let (c, handle) = ReedmanConfig::from_scenario(&s, "reedman-pointer").unwrap();
    let Some(scenarios::TrajectoryConfig::GuidedCircle(path)) = &s.trajectory else {
        panic!("reedman-pointer has a guided circle")
    };
    (ReedmanGuided::new(&c, &handle, path, &arm).unwrap(), arm)
}

/// An input where the arm sits exactly at `q` and the user pushes `force` there.
fn input(arm: &Arm, q: Vec2, force: Vec2, deadman: bool) -> Measurement {
    Measurement {
        t_s: 0.0,
        q,
        dq: Vec2::zeros(),
        tau_act: arm.jacobian(q).transpose() * force,
        motor_current: [0.0; 4],
        handle_force: force,
        deadman_closed: deadman,
    }
}

/// Runs the law on an ideal arm that is always where the law wants it, the user pushing
/// `push` newtons along the pointer, for `cycles` of 1 ms.
fn follow(
    l: &mut ReedmanGuided,
    arm: &Arm,
    q0: Vec2,
    push: f64,
    cycles: usize,
) -> (Vec2, ReedmanOutput) {
    let mut q = q0;
    let mut out = l.step(&input(arm, q, Vec2::zeros(), true), 1e-3).unwrap();
    for _ in 0..cycles {
        out = l
            .step(&input(arm, q, out.pointer * push, true), 1e-3)
            .unwrap();
        q = out.q_ref;
    }
    (q, out)
}

#[test]
fn a_push_along_the_pointer_advances_the_path_at_the_eq_2_speed() {
    let (mut l, arm) = law();
    let q0 = l.path().joint(0.0).unwrap().q;
    let (_, out) = follow(&mut l, &arm, q0, 10.0, 3000);
    // 10 N with F_u,min = 5, F_u,max = 15: xi = 0.5, |V_d| = V_d,max / 2 = 5 mm/s.
    assert!((out.path_speed - 0.005).abs() < 1e-9, "{}", out.path_speed);
    assert!(out.progress > 0.005, "{}", out.progress);
    // Every leading worm turns in its joint's direction of motion, the follower pushes.
    for n in 0..2 {
        let s = out.modes[n].sign();
        let (lead, follow) = match out.modes[n] {
            Mode::BetaUnwinding => (out.motor[2 * n + 1], out.motor[2 * n]),
            Mode::AlphaUnwinding => (out.motor[2 * n], out.motor[2 * n + 1]),
        };
        assert!(
            s * lead >= 0.0 && (s * follow - 0.1).abs() < 1e-12,
            "{n}: {:?}",
            out.motor
        );
    }
}

#[test]
fn no_motion_without_the_user_or_against_the_push() {
    let (mut l, arm) = law();
    let q0 = l.path().joint(0.0).unwrap().q;
    let (q, out) = follow(&mut l, &arm, q0, 10.0, 2000);
    let p = out.pointer;
    // Dead-man switch released: the demand stops at once and the leaders get nothing.
    let o = l.step(&input(&arm, q, p * 10.0, false), 1e-3).unwrap();
    assert!(o.events.handle.deadman_released && !o.moving && o.path_speed == 0.0);
    for n in 0..2 {
        let lead = match o.modes[n] {
            Mode::BetaUnwinding => o.motor[2 * n + 1],
            Mode::AlphaUnwinding => o.motor[2 * n],
        };
        assert_eq!(lead, 0.0);
    }
    // Held again, but pushing against the pointer: eq. (1) fails, nothing advances.
    let before = o.progress;
    let o = l.step(&input(&arm, q, -p * 10.0, true), 1e-3).unwrap();
    assert!(o.events.direction_blocked && !o.moving, "{:?}", o.events);
    let o = l.step(&input(&arm, q, -p * 10.0, true), 1e-3).unwrap();
    assert_eq!(o.progress, before);
    // Too light a push (below F_u,min + margin): nothing either.
    let o = l.step(&input(&arm, q, p * 5.5, true), 1e-3).unwrap();
    assert!(!o.moving);
}

#[test]
fn the_arm_stops_at_a_joint_reversal_until_the_push_turns_to_the_new_cone() {
    let (mut l, arm) = law();
    let first = l.path().next_reversal(0.0);
    let mut q = l.path().joint(0.0).unwrap().q;
    let mut out = l.step(&input(&arm, q, Vec2::zeros(), true), 1e-3).unwrap();
    let mut old_pointer = out.pointer;
    // Follow the pointer until the path reaches the first reversal (17.7 mm of arc).
    for _ in 0..20_000 {
        old_pointer = out.pointer;
        out = l
            .step(&input(&arm, q, old_pointer * 10.0, true), 1e-3)
            .unwrap();
        q = out.q_ref;
        if out.progress >= first - 1e-12 {
            break;
        }
    }
    assert!(
        (out.progress - first).abs() < 1e-9,
        "{} vs {first}",
        out.progress
    );
    assert_eq!(out.path_speed, 0.0, "it arrives at rest");
    // The pointer now shows the cone of the motion to come.
    let sigma = l.path().direction(first).unwrap();
    let tau = arm.jacobian(q).transpose() * out.pointer;
    assert!(
        sigma[0] * tau[0] > 0.0 && sigma[1] * tau[1] > 0.0,
        "{sigma:?} {tau:?}"
    );
    // A hand that keeps pushing the old way does not get the arm past the reversal.
    for _ in 0..500 {
        let o = l
            .step(&input(&arm, q, old_pointer * 10.0, true), 1e-3)
            .unwrap();
        assert_eq!(o.progress, out.progress);
    }
    // Turned to the new pointer, it goes on.
    let mut o = out;
    for _ in 0..500 {
        o = l
            .step(&input(&arm, q, out.pointer * 10.0, true), 1e-3)
            .unwrap();
    }
    assert!(o.progress > first, "{}", o.progress);
}

#[test]
fn a_push_beyond_the_allowable_force_raises_the_alarm_once() {
    let (mut l, arm) = law();
    let q0 = l.path().joint(0.0).unwrap().q;
    let (q, out) = follow(&mut l, &arm, q0, 10.0, 100);
    let o = l
        .step(&input(&arm, q, out.pointer * 35.0, true), 1e-3)
        .unwrap();
    assert!(o.events.handle.force_over_max && o.alarm);
    let o = l
        .step(&input(&arm, q, out.pointer * 35.0, true), 1e-3)
        .unwrap();
    assert!(!o.events.handle.force_over_max && o.alarm);
    assert_eq!(o.events.list().iter().flatten().count(), 0);
}
