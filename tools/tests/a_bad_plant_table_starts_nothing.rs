//! `armloop run` and `armloop simulate` check the plant's own tables (the plant registry's
//! validation) before anything starts: a typo or a bad value in `[plant.motors]` is refused
//! with the file and the field, and no run folder is made.

use tools::launcher::{resolve_scenario, RunRequest};

/// Writes the shipped `microbox-method1` with `replace` replaced by `by`; the error resolving it.
fn refusal(tag: &str, replace: &str, by: &str) -> String {
    let text = scenarios::builtin_scenario("microbox-method1").unwrap();
    assert!(
        text.contains(replace),
        "microbox-method1.toml has no `{replace}`"
    );
    let dir = std::env::temp_dir().join(format!("armloop-badplant-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(&file, text.replacen(replace, by, 1)).unwrap();
    let out = dir.join("run");
    let req = RunRequest {
        scenario: Some(file),
        duration_s: Some(0.5),
        out: Some(out.clone()),
    };
    let e = resolve_scenario(&req).err().map(|e| e.to_string());
    let simulated = tools::simulate::simulate(&tools::simulate::SimulateRequest {
        scenario: req.scenario.clone(),
        duration_s: req.duration_s,
        out: Some(out.clone()),
    });
    assert!(simulated.is_err(), "simulate ran a bad plant table");
    assert!(!out.exists(), "a run folder was made for a bad scenario");
    std::fs::remove_dir_all(&dir).ok();
    e.unwrap_or_else(|| panic!("`{by}` was accepted"))
}

#[test]
fn a_bad_plant_table_is_refused_before_anything_starts() {
    let e = refusal("typo", "dac_bits = 16", "dac_bitz = 16");
    assert!(e.contains("bad.toml") && e.contains("dac_bitz"), "{e}");
    let e = refusal("value", "dac_bits = 16", "dac_bits = 40");
    assert!(
        e.contains("bad.toml") && e.contains("plant.motors.dac_bits"),
        "{e}"
    );
}
