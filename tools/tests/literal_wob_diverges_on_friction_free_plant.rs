//! SEEDS-SPEC §3.2 / errata 002-17: with the Table 2 gains (K_p = 6000, K_d = 10, g_wob = 20)
//! the literal workspace observer (scalar M_n = 0.1 kg) diverges on the friction-free
//! point-mass plant, and the M_x(q) variant stays stable on the very same plant.

use controller::laws::p002_workspace::WobNominal;
use plant_emulator::rigid_plant::RigidPlantConfig;
use scenarios::Scenario;

/// Largest tip error (m) and the fault, if the run ended on one.
fn run(observer: WobNominal) -> (f64, Option<String>) {
    let mut s = Scenario::builtin("microbox-wob-literal-frictionless").unwrap();
    assert_eq!(s.arm.link[0].damping, 0.0);
    let plant: RigidPlantConfig = s.plant_settings("test").unwrap();
    assert!(plant.friction.is_none());
    let name = match observer {
        WobNominal::ScalarMass => "scalar_mass",
        WobNominal::CartesianMass => "cartesian_mass",
    };
    s.law.insert(
        "observer".to_string(),
        scenarios::toml::Value::String(name.to_string()),
    );
    let mut max_err: f64 = 0.0;
    let report = tools::simulate::run_lockstep(&s, "test", |f| {
        max_err = max_err.max((f.x_ref[0] - f.x[0]).hypot(f.x_ref[1] - f.x[1]));
        Ok(())
    })
    .unwrap_or_else(|_| panic!("the lockstep run failed"));
    (max_err, report.safety.fault)
}

#[test]
fn literal_wob_diverges_on_friction_free_plant() {
    let (max_err, fault) = run(WobNominal::ScalarMass);
    // Diverged: the tip left the path by centimetres, or the frames went out of range.
    assert!(
        fault.is_some() || max_err > 0.01,
        "max error {max_err} m, fault {fault:?}"
    );
}

#[test]
fn cartesian_mass_wob_stays_stable_on_the_same_plant() {
    let (max_err, fault) = run(WobNominal::CartesianMass);
    assert_eq!(fault, None);
    assert!(max_err < 1e-3, "max error {max_err} m");
}
