//! Each law's `[law]` table is deserialized and checked beside the law, through the registry,
//! with the scenarios crate's one-line messages naming the file and the field; the registry
//! also refuses a law that does not fit the plant or the trajectory.

use controller::runtime::check_scenario;
use scenarios::Scenario;
use std::path::Path;

/// The error of built-in scenario `name` with the first `replace` replaced by `by`, loaded
/// as `bad.toml` and checked by the controller (the law registry).
fn err(name: &str, replace: &str, by: &str) -> String {
    let text = scenarios::builtin_scenario(name).unwrap();
    assert!(text.contains(replace), "{name}.toml has no `{replace}`");
    let text = text.replacen(replace, by, 1);
    match Scenario::from_toml_str(&text, "bad.toml", Path::new(".")) {
        Err(e) => e.to_string(),
        Ok(s) => match check_scenario(&s, "bad.toml") {
            Ok(_) => panic!("`{by}` was accepted"),
            Err(e) => e.to_string(),
        },
    }
}

#[test]
fn every_shipped_scenario_builds_its_law() {
    for (name, _) in scenarios::BUILTIN_SCENARIOS {
        let s = Scenario::builtin(name).unwrap();
        let c = check_scenario(&s, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(c.law_name(), s.controller.law, "{name}");
    }
}

#[test]
fn the_paper_002_and_001_tables_are_checked_by_their_laws() {
    let e = err("default", "kp = 6000.0", "kp = -1.0");
    assert!(e.contains("bad.toml") && e.contains("law.kp"), "{e}");
    let e = err("suresh-pid", "ki = 1000.0", "ki = 10000.0");
    assert!(e.contains("law.ki") && e.contains("kv kp"), "{e}");
    let e = err("default", "kp = 6000.0", "kpp = 6000.0");
    assert!(e.contains("[law]") && e.contains("kpp"), "{e}");
}

#[test]
fn the_guided_law_table_and_its_force_band_are_checked() {
    let e = err(
        "reedman-pointer",
        "mu_dynamic = [0.10, 0.14]\nepsilon",
        "mu_dynamic = [0.05, 0.14]\nepsilon",
    );
    assert!(
        e.contains("law.model.mu_dynamic[0]") && e.contains("self-lock"),
        "{e}"
    );
    let e = err(
        "reedman-pointer",
        "gate_open_margin = 0.4",
        "gate_open_margin = 0.1",
    );
    assert!(e.contains("law.gate_open_margin"), "{e}");
    let e = err("reedman-pointer", "f_u_max = 15.0", "f_u_max = 4.0");
    assert!(
        e.contains("law.f_u_max") && e.contains("safety.handle.f_u_min"),
        "{e}"
    );
    let e = err(
        "reedman-pointer",
        "ki = [2000.0, 2000.0]",
        "ki = [90000.0, 2000.0]",
    );
    assert!(e.contains("law.alpha.ki[0]") && e.contains("Routh"), "{e}");
    let e = err("reedman-pointer", "f_u_alarm = 30.0", "f_u_alarm = 12.0");
    assert!(
        e.contains("safety.handle.f_u_alarm") && e.contains("law.f_u_max"),
        "{e}"
    );
}

#[test]
fn the_guided_law_without_its_handle_table_names_it() {
    let text = scenarios::builtin_scenario("reedman-pointer").unwrap();
    let i = text.rfind("[safety.handle]").unwrap();
    let s = Scenario::from_toml_str(&text[..i], "bad.toml", Path::new(".")).unwrap();
    let e = check_scenario(&s, "bad.toml").unwrap_err().to_string();
    assert!(e.contains("safety.handle") && e.contains("f_u_min"), "{e}");
}

#[test]
fn a_law_must_fit_the_plant_and_the_trajectory() {
    let e = err(
        "reedman-pointer",
        "model = \"dual_worm_arm\"",
        "model = \"rigid_arm\"",
    );
    assert!(
        e.contains("plant.model") && e.contains("dual_worm_arm"),
        "{e}"
    );
    let e = err(
        "reedman-pointer",
        "single_worm = false",
        "single_worm = true",
    );
    assert!(e.contains("law.single_worm"), "{e}");
    let e = err("default", "law = \"method1\"", "law = \"method9\"");
    assert!(
        e.contains("controller.law") && e.contains("method1") && e.contains("hold"),
        "{e}"
    );
    // A tracking law has nothing to track without a time trajectory.
    let mut s = Scenario::builtin("hold-home").unwrap();
    s.controller.law = "method1".to_string();
    s.law = Scenario::builtin("default").unwrap().law;
    let e = check_scenario(&s, "bad.toml").unwrap_err().to_string();
    assert!(
        e.contains("trajectory") && e.contains("time reference"),
        "{e}"
    );
}
