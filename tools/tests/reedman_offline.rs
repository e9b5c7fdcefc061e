//! Paper 000 end to end, offline (short horizons): the guided circle under the virtual
//! operator with plant truth, through the very ControllerCycle of the controller daemon.

use tools::reproduce::reedman::tracking;
use tools::reproduce::reedman_run;

fn run(name: &str, seconds: f64) -> (reedman_run::RunResult, tools::reproduce::reedman::Tracking) {
    let mut s = scenarios::Scenario::builtin(name).unwrap();
    s.timing.duration_s = Some(seconds);
    let r = reedman_run::run(&s).unwrap();
    let t = tracking(&r, &s).unwrap();
    (r, t)
}

#[test]
fn following_the_pointer_passes_a_joint_reversal_safely_and_the_tangent_push_stalls() {
    // 12 s: the push builds up, the arm starts, joint 1 reverses near 5.8 s, and goes on.
    let (p, pt) = run("reedman-pointer", 12.0);
    assert_eq!(p.fault, None);
    assert_eq!(pt.motion_against_user_samples, 0, "{:?}", p.truth);
    assert_eq!(pt.motion_without_user_samples, 0, "{:?}", p.truth);
    assert!(
        pt.max_error_m < 1.6e-3,
        "peak tip error {} m",
        pt.max_error_m
    );
    // Beyond the first joint reversal (40.6 deg of arc after the start).
    assert!(
        pt.progress_fraction > 0.14,
        "progress {}",
        pt.progress_fraction
    );
    assert!(
        pt.events.contains_key("direction_blocked"),
        "{:?}",
        pt.events
    );
    let (t, tt) = run("reedman-tangent", 12.0);
    assert_eq!(tt.motion_against_user_samples, 0, "{:?}", t.truth);
    assert_eq!(tt.motion_without_user_samples, 0, "{:?}", t.truth);
    // The tangent push stops at the first reversal: 40.6 of 360 deg.
    assert!(
        tt.progress_fraction < 0.12,
        "tangent progress {}",
        tt.progress_fraction
    );
    assert!(pt.progress_fraction > tt.progress_fraction + 0.02);
}

#[test]
fn an_offline_run_repeats_bit_for_bit() {
    let (a, _) = run("reedman-pointer", 2.0);
    let (b, _) = run("reedman-pointer", 2.0);
    assert_eq!(a.samples, b.samples);
}
