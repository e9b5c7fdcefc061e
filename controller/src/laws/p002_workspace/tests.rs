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
