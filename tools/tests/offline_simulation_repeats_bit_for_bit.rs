//! `armloop simulate` is repeatable bit for bit: the same scenario (with seeded drive noise)
//! run twice writes byte-identical telemetry.csv files.

use plant_emulator::rigid_plant::RigidPlantConfig;
use scenarios::Scenario;

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("armloop-bitexact-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn offline_simulation_repeats_bit_for_bit() {
    let s = Scenario::builtin("microbox-method3").unwrap();
    let plant: RigidPlantConfig = s.plant_settings("microbox-method3").unwrap();
    assert!(
        plant.noise.as_ref().is_some_and(|n| n.current_std_a > 0.0),
        "the scenario must draw noise"
    );
    let (a, b) = (tmp("a"), tmp("b"));
    let sa = tools::simulate::simulate_into(&s, "builtin:microbox-method3", &a).unwrap();
    let sb = tools::simulate::simulate_into(&s, "builtin:microbox-method3", &b).unwrap();
    let ta = std::fs::read(a.join("telemetry.csv")).unwrap();
    let tb = std::fs::read(b.join("telemetry.csv")).unwrap();
    assert!(ta.len() > 100_000, "{} bytes", ta.len());
    assert!(ta == tb, "telemetry differs between two offline runs");
    assert_eq!(sa.tracking, sb.tracking);
    assert_eq!(sa.mode, "offline");
    // Another seed gives another run: the noise really enters.
    let mut s2 = s.clone();
    let mut plant2 = plant.clone();
    if let Some(n) = plant2.noise.as_mut() {
        n.seed += 1;
    }
    s2.plant.set_settings(&plant2).unwrap();
    let c = tmp("c");
    tools::simulate::simulate_into(&s2, "seed+1", &c).unwrap();
    assert!(std::fs::read(c.join("telemetry.csv")).unwrap() != ta);
    for d in [a, b, c] {
        std::fs::remove_dir_all(d).ok();
    }
}
