//! Optional parts of `[plant]`: joint friction, the Micro-Box rig's DC motors and D/A, seeded
//! sensor noise, and the angle frame the file's angles are written in. (Suresh's disturbance,
//! `[plant.disturbance]`, shares `DisturbanceConfig` with the law that may cancel it.)

use serde::{Deserialize, Serialize};

/// Which angle frame joint angles in the file are written in (SEEDS-SPEC §0.1). Loading
/// converts frame B to frame A once, with `arm_model::frame_b_to_a`; a loaded scenario is
/// always in frame A.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AngleFrame {
    /// q1 from +x (armloop's one convention).
    #[default]
    A,
    /// q1 from the downward vertical (paper 001).
    B,
}

/// `[plant.friction]`: joint friction beyond the arm file's viscous `damping`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionConfig {
    /// Extra viscous friction (N m s/rad), per joint (e.g. V_n of 001 eq. (6)).
    #[serde(default)]
    pub viscous: [f64; 2],
    /// Coulomb friction F_c (N m), per joint, at the joint (after the gearbox).
    #[serde(default)]
    pub coulomb: [f64; 2],
    /// sign(q') is evaluated as tanh(q' / this) (rad/s) so the integrator sees a continuous
    /// right-hand side.
    #[serde(default = "default_coulomb_smoothing")]
    pub coulomb_smoothing_rad_s: f64,
}

fn default_coulomb_smoothing() -> f64 {
    1e-2
}

/// How the motor driver turns the current reference into motor current.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriveKind {
    /// A PWM voltage drive: V = R i_ref, i = (V − K_e omega_m) / R (back-EMF subtracts).
    #[default]
    Voltage,
    /// An ideal current loop: i = i_ref (within the supply's back-EMF limit).
    Current,
}

/// `[plant.motors]`: one DC geared motor per joint (the Micro-Box rig, 002 Sec. 2 and (4.11)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorConfig {
    /// K_t (N m/A), = back-EMF constant K_e (V s/rad).
    pub torque_constant: f64,
    /// Gear ratio N (motor turns per joint turn).
    pub gear_ratio: f64,
    /// Rotor inertia J_m (kg m^2, motor side); N^2 J_m is added to each joint's inertia.
    pub rotor_inertia: f64,
    /// Armature resistance R (Ohm).
    pub resistance_ohm: f64,
    /// Supply voltage (V): sets the top speed V / (K_e N).
    pub supply_voltage_v: f64,
    /// The driver's current limit (A).
    pub current_limit_a: f64,
    /// Voltage or current drive.
    #[serde(default)]
    pub drive: DriveKind,
    /// Resolution of the D/A that carries the current reference (bits).
    pub dac_bits: u32,
    /// The current reference at D/A full scale (+10 V), A.
    pub dac_full_scale_a: f64,
}

/// `[plant.noise]`: seeded sensor noise (xoshiro256++ seeded with SplitMix64), so an offline
/// run repeats bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseConfig {
    /// PRNG seed.
    pub seed: u64,
    /// Gaussian noise on each joint angle before the encoder quantizes it (rad, std).
    #[serde(default)]
    pub q_std_rad: [f64; 2],
    /// Gaussian noise on a measured joint velocity (rad/s, std); with `velocity_sensor`.
    #[serde(default)]
    pub dq_std_rad_s: [f64; 2],
    /// Gaussian noise on the motor current, held for one period (A, std): drive ripple.
    #[serde(default)]
    pub current_std_a: f64,
}
