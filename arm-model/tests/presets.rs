//! The arm presets in scenarios/arms/ load, validate, and hold the papers' values.

use std::path::PathBuf;

use arm_model::{Arm, ArmParams};

fn preset(name: &str) -> ArmParams {
    let path: PathBuf = [env!("CARGO_MANIFEST_DIR"), "..", "scenarios", "arms", name]
        .iter()
        .collect();
    match ArmParams::load(&path) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn all_presets_load_and_validate() {
    for (file, name) in [
        ("microbox.toml", "microbox"),
        ("suresh.toml", "suresh"),
        ("reedman.toml", "reedman"),
    ] {
        let p = preset(file);
        assert_eq!(p.name, name);
        p.validate(file).expect("validated on load already");
        Arm::try_new(&p).expect("builds an arm");
        // The canonical form of a preset reads back identically.
        let again = ArmParams::from_toml_str(&p.to_toml_string(), file).expect("round trip");
        assert_eq!(again, p);
    }
}

#[test]
fn microbox_preset_is_paper_002() {
    let p = preset("microbox.toml");
    assert_eq!(p.gravity, 0.0);
    for l in &p.link {
        assert_eq!((l.length, l.mass, l.com, l.inertia), (0.12, 0.1, 0.12, 0.0));
    }
}

#[test]
fn suresh_preset_is_paper_001_with_joint_inertias_moved_to_the_com() {
    let p = preset("suresh.toml");
    assert_eq!(p.gravity, 9.8);
    let joint_inertia: Vec<f64> = p
        .link
        .iter()
        .map(|l| l.inertia + l.mass * l.com * l.com)
        .collect();
    assert!(
        (joint_inertia[0] - 0.075).abs() < 1e-12,
        "I1 = {}",
        joint_inertia[0]
    );
    assert!(
        (joint_inertia[1] - 0.014).abs() < 1e-12,
        "I2 = {}",
        joint_inertia[1]
    );
    assert_eq!((p.link[0].damping, p.link[1].damping), (0.3, 0.5));
    assert_eq!((p.link[0].length, p.link[1].length), (0.3, 0.1));
}

#[test]
fn reedman_preset_has_the_paper_000_lengths() {
    let p = preset("reedman.toml");
    assert_eq!(p.gravity, 0.0);
    assert_eq!((p.link[0].length, p.link[1].length), (0.450, 0.415));
    assert_eq!((p.link[0].damping, p.link[1].damping), (0.005, 0.005));
    let arm = Arm::new(&p);
    let (lo, hi) = arm.reach();
    assert!((lo - 0.035).abs() < 1e-12 && (hi - 0.865).abs() < 1e-12); // SEEDS-SPEC §1.3
}
