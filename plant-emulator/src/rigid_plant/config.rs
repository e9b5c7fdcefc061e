//! The rigid-arm plants' own config (`model = "rigid_arm"` / `"microbox_rig"`): what they
//! deserialize from their raw `[plant]` table (integration, encoders, velocity sensor, and the
//! optional parts: joint friction, 001's disturbance, the Micro-Box rig's DC motors and D/A,
//! seeded sensor noise), and its validation. (Suresh's disturbance, `[plant.disturbance]`,
//! shares `scenarios::DisturbanceConfig` with the law that may cancel it.)

use scenarios::checks::{all_non_negative, invalid, non_negative, positive};
use scenarios::{DisturbanceConfig, PlantModel, Scenario, ScenarioError, VelocityEstimatorConfig};
use serde::{Deserialize, Serialize};

/// `[plant]` of a rigid-arm plant, beside the keys `scenarios` keeps (`model`, `initial_q`,
/// ...). Unknown keys are refused here, by name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidPlantConfig {
    /// Fixed integration sub-steps per period.
    #[serde(default = "default_substeps")]
    pub substeps: u32,
    /// Encoder counts per revolution (980 on the Micro-Box rig: 245 ppr × 4).
    pub encoder_counts_per_rev: u32,
    /// The plant reports its true joint velocity (a tachometer; `HAS_VELOCITY`).
    #[serde(default)]
    pub velocity_sensor: bool,
    /// Joint friction beyond the arm file's damping.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionConfig>,
    /// 001 eq. (7): tau_d = k(t) sign(q'), in the plant only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<DisturbanceConfig>,
    /// The DC geared motors of `model = "microbox_rig"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motors: Option<MotorConfig>,
    /// Seeded sensor noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseConfig>,
    /// The joint drives' torque rating (N m per joint): every joint torque the rigid arm is
    /// given is clamped to it before it reaches the physics (the Micro-Box rig's limit is its
    /// motors' `current_limit_a`).
    #[serde(default = "default_drive_torque_limit")]
    pub drive_torque_limit_nm: [f64; 2],
    /// The joints' holding brakes: the most torque each holds (N m). Absent: the drive
    /// torque limit, ASSUMPTION: a holding brake is sized at least to the torque its drive
    /// can exert (spring-applied servo brakes are commonly rated at or above the motor's
    /// torque), so that the arm's own drive cannot push through it either.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub brake_holding_torque_nm: Option<[f64; 2]>,
}

fn default_substeps() -> u32 {
    10
}

/// ASSUMPTION (no paper gives the rigid arm's drive rating): 100 N m per joint, about three
/// times the largest demand of a built-in scenario that converges (31.5 N m at joint 1 of
/// `suresh-matsuoka`, from `armloop simulate`'s telemetry), so that a correct controller never
/// meets it and a broken one is still held to a torque such drives could deliver. A real
/// arm's plant table sets its drives' rating here.
fn default_drive_torque_limit() -> [f64; 2] {
    [100.0, 100.0]
}

/// Encoders need at least one count per quadrant.
pub fn validate_encoder(counts_per_rev: u32, file: &str) -> Result<(), ScenarioError> {
    if counts_per_rev < 4 {
        return Err(invalid(
            file,
            "plant.encoder_counts_per_rev",
            counts_per_rev,
            "must be >= 4 counts per revolution",
        ));
    }
    Ok(())
}

impl RigidPlantConfig {
    /// The brakes' holding torque per joint (N m): `brake_holding_torque_nm`, or the drive
    /// torque limit.
    pub fn brake_holding_torque(&self) -> [f64; 2] {
        self.brake_holding_torque_nm
            .unwrap_or(self.drive_torque_limit_nm)
    }

    /// Checks the parts, and the pairing of the plant with the controller's estimator.
    pub fn validate(&self, s: &Scenario, file: &str) -> Result<(), ScenarioError> {
        if !(1..=1000).contains(&self.substeps) {
            return Err(invalid(
                file,
                "plant.substeps",
                self.substeps,
                "must be 1..=1000",
            ));
        }
        validate_encoder(self.encoder_counts_per_rev, file)?;
        let torques = [
            (
                "plant.drive_torque_limit_nm",
                Some(self.drive_torque_limit_nm),
            ),
            (
                "plant.brake_holding_torque_nm",
                self.brake_holding_torque_nm,
            ),
        ];
        for (key, values) in torques {
            for (j, &t) in values.iter().flatten().enumerate() {
                if !(t.is_finite() && t > 0.0) {
                    return Err(invalid(
                        file,
                        key,
                        format!("{t} (joint {})", j + 1),
                        "must be a finite torque > 0 N m per joint",
                    ));
                }
            }
        }
        if let Some(f) = &self.friction {
            all_non_negative(file, "plant.friction.viscous", &f.viscous, "N m s/rad")?;
            all_non_negative(file, "plant.friction.coulomb", &f.coulomb, "N m")?;
            positive(
                file,
                "plant.friction.coulomb_smoothing_rad_s",
                f.coulomb_smoothing_rad_s,
                "rad/s",
            )?;
        }
        if let Some(d) = &self.disturbance {
            d.validate("plant.disturbance", file)?;
        }
        if let Some(n) = &self.noise {
            all_non_negative(file, "plant.noise.q_std_rad", &n.q_std_rad, "rad")?;
            all_non_negative(file, "plant.noise.dq_std_rad_s", &n.dq_std_rad_s, "rad/s")?;
            non_negative(file, "plant.noise.current_std_a", n.current_std_a, "A")?;
        }
        if let Some(m) = &self.motors {
            m.validate(file)?;
        }
        if s.plant.model == PlantModel::MicroboxRig && self.motors.is_none() {
            return Err(invalid(
                file,
                "plant.motors",
                "missing",
                "model = \"microbox_rig\" needs a [plant.motors] table (torque_constant, gear_ratio, rotor_inertia, resistance_ohm, supply_voltage_v, current_limit_a, dac_bits, dac_full_scale_a)",
            ));
        }
        if s.controller.velocity == VelocityEstimatorConfig::Measured && !self.velocity_sensor {
            return Err(invalid(
                file,
                "controller.velocity.estimator",
                "measured",
                "needs a plant that measures velocity: set [plant] velocity_sensor = true, or choose backward_difference, filtered_difference or observer",
            ));
        }
        Ok(())
    }
}

impl MotorConfig {
    fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let m = self;
        positive(
            file,
            "plant.motors.torque_constant",
            m.torque_constant,
            "N m/A",
        )?;
        positive(file, "plant.motors.gear_ratio", m.gear_ratio, "")?;
        non_negative(
            file,
            "plant.motors.rotor_inertia",
            m.rotor_inertia,
            "kg m^2",
        )?;
        positive(file, "plant.motors.resistance_ohm", m.resistance_ohm, "Ohm")?;
        positive(
            file,
            "plant.motors.supply_voltage_v",
            m.supply_voltage_v,
            "V",
        )?;
        positive(file, "plant.motors.current_limit_a", m.current_limit_a, "A")?;
        positive(
            file,
            "plant.motors.dac_full_scale_a",
            m.dac_full_scale_a,
            "A",
        )?;
        if !(2..=24).contains(&m.dac_bits) {
            return Err(invalid(
                file,
                "plant.motors.dac_bits",
                m.dac_bits,
                "must be 2..=24 bits",
            ));
        }
        Ok(())
    }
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
