//! Tests of paper 002's law tables against the loop period (the workspace observer's bound).

use scenarios::Scenario;

/// Built-in `microbox-method3` with `g_wob` (rad/s) at `period_us`, built by the registry.
fn build(g_wob: f64, period_us: u64) -> Result<(), String> {
    let text = scenarios::builtin_scenario("microbox-method3").ok_or("no microbox-method3")?;
    let text = text
        .replacen("g_wob = 20.0 ", &format!("g_wob = {g_wob:?} "), 1)
        .replacen("period_us = 1000 ", &format!("period_us = {period_us} "), 1)
        .replacen(
            "deadline_budget_us = 500",
            &format!("deadline_budget_us = {}", period_us / 2),
            1,
        );
    let s = Scenario::from_toml_str(&text, "bad.toml", std::path::Path::new("."))
        .map_err(|e| e.to_string())?;
    crate::laws::build(&s, "bad.toml")
        .map(|_| ())
        .map_err(|e| e.to_string())
}

#[test]
fn f19_observer_bandwidth_beyond_the_discrete_bound_is_refused() {
    assert_eq!(build(20.0, 1000), Ok(()), "the paper's g_wob = 20 rad/s at 1 ms");
    // 1500 rad/s at 1 ms: g_wob T = 1.5, beyond the discrete observer loop's bound.
    let e = build(1500.0, 1000).expect_err("g_wob = 1500 rad/s at a 1 ms period was accepted");
    assert!(e.contains("bad.toml") && e.contains("law.g_wob"), "{e}");
    // The same g_wob is fine at a shorter period (the bound is a product with T).
    assert_eq!(build(1500.0, 500), Ok(()), "g_wob = 1500 rad/s at 0.5 ms");
}

/// The observer's own loop of `WOB_MAX_G_TIMES_PERIOD`'s derivation, run with the real
/// `WorkspaceObserver`: a unit mass, the outer gains zero, the command of step k applied over
/// step k + 1 (one period of delay, held). Returns |x'| after `steps` from x' = 1 m/s.
fn observer_loop(g_times_t: f64, steps: usize) -> f64 {
    use super::{WobNominal, WorkspaceObserver};
    use arm_model::{Mat2, Vec2};
    let t = 1e-3;
    let mut wob = WorkspaceObserver::new(g_times_t / t, 1.0, WobNominal::ScalarMass);
    let (mut v, mut applied) = (Vec2::new(1.0, 0.0), Vec2::zeros());
    for _ in 0..steps {
        let f_ref = wob.observe(v, &Mat2::identity(), t); // M a = 0: F_ref = F_dis_hat
        wob.commit(f_ref, v, &Mat2::identity());
        v += applied * t; // the plant applies the previous command over this period
        applied = f_ref;
    }
    v.norm()
}

#[test]
fn the_observer_loop_bound_is_where_the_code_diverges() {
    use super::config::WOB_MAX_G_TIMES_PERIOD as B;
    let below = observer_loop(0.95 * B, 2000);
    let above = observer_loop(1.05 * B, 2000);
    assert!(below < 1e-3, "g T = 0.95: |x'| = {below:e} should decay");
    assert!(above > 1e3, "g T = 1.05: |x'| = {above:e} should grow");
}
