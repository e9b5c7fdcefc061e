//! Shared helpers for the arm-model tests: a seeded random generator and test arms.
#![allow(dead_code)]

use arm_model::{Arm, ArmParams, Link, Vec2};

/// SplitMix64: small, seeded, reproducible (no rand dependency).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    pub fn vec2(&mut self, lo: f64, hi: f64) -> Vec2 {
        Vec2::new(self.uniform(lo, hi), self.uniform(lo, hi))
    }
}

pub fn link(length: f64, mass: f64, com: f64, inertia: f64, damping: f64) -> Link {
    Link {
        length,
        mass,
        com,
        inertia,
        damping,
    }
}

/// Paper 002's arm (SEEDS-SPEC §3.1): point masses 0.1 kg at the ends of 0.12 m links.
pub fn microbox_params(damping: f64) -> ArmParams {
    ArmParams {
        name: "microbox".into(),
        gravity: 0.0,
        link: vec![
            link(0.12, 0.1, 0.12, 0.0, damping),
            link(0.12, 0.1, 0.12, 0.0, damping),
        ],
    }
}

/// Paper 001's arm (SEEDS-SPEC §2.1), COM inertias, with the given gravity and damping.
pub fn suresh_params(gravity: f64, damping: bool) -> ArmParams {
    let (b1, b2) = if damping { (0.3, 0.5) } else { (0.0, 0.0) };
    ArmParams {
        name: "suresh".into(),
        gravity,
        link: vec![
            link(0.3, 2.8, 0.15, 0.012, b1),
            link(0.1, 1.18, 0.05, 0.01105, b2),
        ],
    }
}

/// A deliberately asymmetric general arm (COM off centre, non-zero inertias, l1 != l2).
pub fn general_params(gravity: f64) -> ArmParams {
    ArmParams {
        name: "general".into(),
        gravity,
        link: vec![
            link(0.45, 2.0, 0.31, 0.03, 0.02),
            link(0.25, 0.7, 0.17, 0.008, 0.01),
        ],
    }
}

pub fn arm(params: &ArmParams) -> Arm {
    match Arm::try_new(params) {
        Ok(a) => a,
        Err(e) => panic!("test arm invalid: {e}"),
    }
}

/// Every test arm, with a label.
pub fn all_arms() -> Vec<(&'static str, Arm)> {
    vec![
        ("microbox", arm(&microbox_params(0.005))),
        ("suresh", arm(&suresh_params(9.8, true))),
        ("general", arm(&general_params(9.81))),
    ]
}
