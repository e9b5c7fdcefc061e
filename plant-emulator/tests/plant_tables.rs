//! The plants' own `[plant]` keys, as the plant registry deserializes and checks them: every
//! shipped scenario passes, its typed config written back gives the same config, and a bad
//! key or value is refused with the file and the field (`armloop run`, `armloop simulate` and
//! the plant binary call this check before anything starts).

use plant_emulator::dual_worm::{edit_rig_config, rig_config, WormRigConfig};
use plant_emulator::registry;
use plant_emulator::rigid_plant::RigidPlantConfig;
use scenarios::{Scenario, BUILTIN_SCENARIOS};
use serde::{de::DeserializeOwned, Serialize};
use std::fmt::Debug;
use std::path::Path;

/// Scenario `name` with `replace` replaced by `by`, loaded and its plant checked.
fn check(name: &str, replace: &str, by: &str) -> Result<Scenario, String> {
    let text = scenarios::builtin_scenario(name).unwrap();
    assert!(text.contains(replace), "{name}.toml has no `{replace}`");
    let s = Scenario::from_toml_str(&text.replacen(replace, by, 1), "bad.toml", Path::new("."))
        .map_err(|e| e.to_string())?;
    registry::validate(&s, "bad.toml").map_err(|e| e.to_string())?;
    Ok(s)
}

fn err(name: &str, replace: &str, by: &str) -> String {
    match check(name, replace, by) {
        Ok(_) => panic!("{name}: `{by}` was accepted"),
        Err(e) => e,
    }
}

/// The typed config of `s`, written back into its raw table and through a file, reads back
/// equal.
fn round_trips<T: DeserializeOwned + Serialize + PartialEq + Debug>(s: &Scenario) {
    let c: T = s.plant_settings(&s.name).unwrap();
    let mut typed = s.clone();
    typed.plant.set_settings(&c).unwrap();
    let text = typed.to_toml_string().unwrap();
    let back = Scenario::from_toml_str(&text, "typed.toml", Path::new(".")).unwrap();
    assert_eq!(
        back.plant_settings::<T>("typed.toml").unwrap(),
        c,
        "{}",
        s.name
    );
    registry::validate(&back, "typed.toml").unwrap_or_else(|e| panic!("{}: {e}", s.name));
}

#[test]
fn every_shipped_plant_table_passes_and_round_trips_through_its_type() {
    for (name, _) in BUILTIN_SCENARIOS {
        let s = Scenario::builtin(name).unwrap();
        registry::validate(&s, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        if s.plant.model.worm_driven() {
            round_trips::<WormRigConfig>(&s);
        } else {
            round_trips::<RigidPlantConfig>(&s);
        }
    }
}

#[test]
fn an_edit_through_the_typed_config_reaches_the_raw_table() {
    let mut s = Scenario::builtin("reedman-pointer").unwrap();
    edit_rig_config(&mut s, |c| {
        if let Some(p) = c.dual_worm.as_mut() {
            p.sensors.seed = 4242;
        }
    })
    .unwrap();
    let seed = rig_config(&s).unwrap().dual_worm.map(|p| p.sensors.seed);
    assert_eq!(seed, Some(4242));
}

#[test]
fn an_unknown_plant_key_is_refused_by_name() {
    let e = err("suresh-pid", "substeps = 20", "substepz = 20");
    assert!(e.contains("bad.toml") && e.contains("substepz"), "{e}");
    let e = err("microbox-method1", "dac_bits = 16", "dac_bitz = 16");
    assert!(e.contains("bad.toml") && e.contains("dac_bitz"), "{e}");
}

#[test]
fn a_bad_rigid_plant_value_names_the_field() {
    let e = err("microbox-method1", "dac_bits = 16", "dac_bits = 40");
    assert!(e.contains("plant.motors.dac_bits"), "{e}");
    let e = err("suresh-pid", "substeps = 20", "substeps = 0");
    assert!(e.contains("plant.substeps"), "{e}");
    let text = scenarios::builtin_scenario("microbox-method1").unwrap();
    let mut s = Scenario::from_toml_str(text, "bad.toml", Path::new(".")).unwrap();
    s.plant.settings.remove("motors");
    let e = registry::validate(&s, "bad.toml").unwrap_err().to_string();
    assert!(
        e.contains("plant.motors") && e.contains("microbox_rig"),
        "{e}"
    );
}

#[test]
fn a_measured_velocity_without_a_sensor_is_refused() {
    let e = err(
        "suresh-pid",
        "velocity_sensor = true",
        "velocity_sensor = false",
    );
    assert!(
        e.contains("controller.velocity.estimator") && e.contains("velocity_sensor"),
        "{e}"
    );
}

#[test]
fn a_worm_that_would_not_self_lock_is_refused_by_name() {
    let e = err(
        "reedman-pointer",
        "mu_dynamic = [0.10, 0.14]\nepsilon = 0.001\nlead_angle = 0.05236\n\n[plant.dual_worm.motor]",
        "mu_dynamic = [0.05, 0.14]\nepsilon = 0.001\nlead_angle = 0.05236\n\n[plant.dual_worm.motor]",
    );
    assert!(
        e.contains("bad.toml")
            && e.contains("plant.dual_worm.joint.mu_dynamic[0]")
            && e.contains("self-lock"),
        "{e}"
    );
}

#[test]
fn the_worm_rig_and_its_path_must_belong_together() {
    let e = err(
        "reedman-pointer",
        "kind = \"guided_circle\"",
        "kind = \"suresh_circle\"\nomega_rad_s = 1.0",
    );
    assert!(e.contains("trajectory"), "{e}");
    let e = err(
        "reedman-pointer",
        "initial_q = [-0.4474627493818575, 1.4657681874647324]",
        "initial_q = [-0.40, 1.4657681874647324]",
    );
    assert!(
        e.contains("plant.initial_q") && e.contains("off the guided circle"),
        "{e}"
    );
}

#[test]
fn the_operator_script_is_checked() {
    let e = err("reedman-pointer", "push = \"pointer\"", "push = \"fixed\"");
    assert!(e.contains("plant.operator.fixed_direction"), "{e}");
    let e = err(
        "reedman-pointer",
        "releases = [[20.0, 22.0]]",
        "releases = [[20.0, 19.0]]",
    );
    assert!(e.contains("plant.operator.releases[0]"), "{e}");
    let e = err(
        "reedman-pointer",
        "force_profile = [[0.0, 0.0], [0.5, 0.0]",
        "force_profile = [[0.0, 0.0], [0.0, 0.0]",
    );
    assert!(e.contains("plant.operator.force_profile[1][0]"), "{e}");
    let e = err(
        "reedman-pointer",
        "substep_hz = 50000.0",
        "substep_hz = 10.0",
    );
    assert!(e.contains("plant.dual_worm.substep_hz"), "{e}");
}

#[test]
fn the_plant_binary_refuses_a_bad_plant_table_before_it_serves() {
    let text = scenarios::builtin_scenario("microbox-method1").unwrap();
    let dir = std::env::temp_dir().join(format!("armloop-plantbin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(&file, text.replacen("dac_bits = 16", "dac_bits = 40", 1)).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_plant-emulator"))
        .args(["run", "--max-ticks", "1", "--scenario"])
        .arg(&file)
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the plant started: {stderr}");
    assert!(
        stderr.contains("bad.toml") && stderr.contains("plant.motors.dac_bits"),
        "{stderr}"
    );
}
