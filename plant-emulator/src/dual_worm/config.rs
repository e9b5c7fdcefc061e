//! The dual-worm rig's own config (`[plant.dual_worm]`, `[plant.operator]` beside it): what
//! `model = "dual_worm_arm"` / `"single_worm_arm"` deserialize from their raw `[plant]` table,
//! and its validation (every message names the file, the field and what is allowed). The
//! Table 3 joint values are `scenarios::WormJointTable`, which the guided law's model shares.

use super::operator_config::{validate_operator, OperatorConfig};
use scenarios::checks::{invalid, non_negative, positive};
use scenarios::{validate_worm_table, Scenario, ScenarioError, TrajectoryConfig, WormJointTable};
use serde::{Deserialize, Serialize};

/// `[plant]` of a worm-driven rig, beside the keys `scenarios` keeps (`model`, `initial_q`,
/// ...): the encoders, the rig and its operator. Unknown keys are refused here, by name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WormRigConfig {
    /// Encoder counts per revolution of each joint.
    pub encoder_counts_per_rev: u32,
    /// The worm-driven joints, compliance, motors and sensors.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dual_worm: Option<DualWormPlantConfig>,
    /// The virtual operator at the handle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub operator: Option<OperatorConfig>,
}

/// `[plant.dual_worm.motor]`: the geared DC motor that turns each worm, and its digital PI
/// current loop (000 Sec. 6: "closed-loop regulation of the motor output torque ... by
/// measuring the armature current and implementing a digital PI controller"). Every value is
/// at the worm shaft (gearhead included) and every one is an ASSUMPTION (not reported).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WormMotorConfig {
    /// K_t = K_e at the worm shaft (N m/A = V s/rad).
    pub torque_constant: f64,
    /// Armature resistance (Ohm).
    pub resistance_ohm: f64,
    /// Armature inductance (H).
    pub inductance_h: f64,
    /// Supply voltage (V); with K_e it sets the top worm speed.
    pub supply_voltage_v: f64,
    /// Current limit of the drive (A): the current reference is clamped to it.
    pub current_limit_a: f64,
    /// Proportional gain of the current PI (V/A).
    pub current_kp: f64,
    /// Integral gain of the current PI (V/(A s)).
    pub current_ki: f64,
}

/// `[plant.dual_worm.sensors]`: strain gauges, current sensing and the handle's force sensor,
/// each through a 12-bit A/D (000 Sec. 6 [PAPER]) with seeded Gaussian noise (ranges and noise
/// are ASSUMPTIONS).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DualWormSensorConfig {
    /// A/D resolution (bits); the paper's 12.
    pub adc_bits: u32,
    /// Strain-gauge link torque at A/D full scale (N m, ±).
    pub torque_full_scale: f64,
    /// Strain-gauge noise, one standard deviation (N m).
    pub torque_noise: f64,
    /// Armature current at A/D full scale (A, ±).
    pub current_full_scale: f64,
    /// Current-sense noise, one standard deviation (A).
    pub current_noise: f64,
    /// Handle force at A/D full scale (N, ±, per axis).
    pub force_full_scale: f64,
    /// Handle force noise, one standard deviation (N, per axis).
    pub force_noise: f64,
    /// Seed of the noise generator (runs repeat bit for bit).
    pub seed: u64,
}

/// `[plant.dual_worm]`: the emulated joints of paper 000 (physics, not the paper's model):
/// worm wheel, two worms (one for `model = "single_worm_arm"`) behind backlash dead zones with
/// stiff contact, stick-slip thread friction, geared DC motors with a PI current loop, a
/// torsional link compliance outboard of the encoder, and the sensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DualWormPlantConfig {
    /// Table 3 values the physics uses (both joints).
    pub joint: WormJointTable,
    /// Backlash of each mesh, measured at the wheel (deg).
    pub backlash_deg: f64,
    /// Contact stiffness of a mesh along its line of action, at the wheel (N m/rad).
    pub mesh_stiffness: f64,
    /// Contact damping of a mesh, at the wheel (N m s/rad).
    pub mesh_damping: f64,
    /// Torsional stiffness between wheel (encoder side) and link, per joint (N m/rad).
    pub link_stiffness: [f64; 2],
    /// Damping of that compliance, per joint (N m s/rad).
    pub link_damping: [f64; 2],
    /// `false` replaces the compliance by `rigid_link_stiffness` (same damping ratio).
    #[serde(default = "default_true")]
    pub link_compliance: bool,
    /// The stiffness that stands for "rigid" when `link_compliance = false` (N m/rad).
    #[serde(default = "default_rigid")]
    pub rigid_link_stiffness: f64,
    /// Physics sub-steps per second (the contact is stiff: tens of kHz).
    pub substep_hz: f64,
    /// The worm motors.
    pub motor: WormMotorConfig,
    /// The sensors.
    pub sensors: DualWormSensorConfig,
}

impl WormRigConfig {
    /// Checks the rig against the whole scenario: its operator follows the predefined path, so
    /// it needs the guided circle and the arm must start on it, and the rig needs its tables.
    /// Which law may drive it (one that commands worm motor torques) is the controller's law
    /// registry's check.
    pub fn validate(&self, s: &Scenario, file: &str) -> Result<(), ScenarioError> {
        crate::rigid_plant::validate_encoder(self.encoder_counts_per_rev, file)?;
        let Some(TrajectoryConfig::GuidedCircle(circle)) = &s.trajectory else {
            return Err(invalid(
                file,
                "trajectory.kind",
                "not guided_circle",
                "the worm-driven plants' operator follows a predefined path: use kind = \"guided_circle\"",
            ));
        };
        let p = self.dual_worm.as_ref().ok_or_else(|| {
            invalid(file, "plant.dual_worm", "missing", "the worm-driven plants need a [plant.dual_worm] table (joint, backlash, contact, compliance, motor, sensors)")
        })?;
        validate_dual_worm_plant(p, file)?;
        let o = self.operator.as_ref().ok_or_else(|| {
            invalid(file, "plant.operator", "missing", "the worm-driven plants need a [plant.operator] table: the virtual person at the handle")
        })?;
        validate_operator(o, file)?;
        // The arm must start on the path (the guided law starts at the nearest path point).
        let arm = arm_model::Arm::new(&s.arm);
        let tip = arm.forward(arm_model::Vec2::new(
            s.plant.initial_q[0],
            s.plant.initial_q[1],
        ));
        let off =
            (tip - arm_model::Vec2::new(circle.center[0], circle.center[1])).norm() - circle.radius;
        if off.abs() > 1e-3 {
            return Err(invalid(
                file,
                "plant.initial_q",
                format!("{:?}", s.plant.initial_q),
                &format!(
                    "puts the tip {:.2} mm off the guided circle; start within 1 mm of it",
                    off.abs() * 1e3
                ),
            ));
        }
        Ok(())
    }
}

fn default_true() -> bool {
    true
}
fn default_rigid() -> f64 {
    1.0e6
}

fn each_positive(file: &str, field: &str, v: &[f64], unit: &str) -> Result<(), ScenarioError> {
    for (i, x) in v.iter().enumerate() {
        positive(file, &format!("{field}[{i}]"), *x, unit)?;
    }
    Ok(())
}

/// Checks `[plant.dual_worm]`.
pub fn validate_dual_worm_plant(p: &DualWormPlantConfig, file: &str) -> Result<(), ScenarioError> {
    validate_worm_table(&p.joint, file, "plant.dual_worm.joint")?;
    if !(p.backlash_deg.is_finite() && (0.0..=5.0).contains(&p.backlash_deg)) {
        return Err(invalid(
            file,
            "plant.dual_worm.backlash_deg",
            p.backlash_deg,
            "must be in [0, 5] deg",
        ));
    }
    positive(
        file,
        "plant.dual_worm.mesh_stiffness",
        p.mesh_stiffness,
        "N m/rad",
    )?;
    non_negative(
        file,
        "plant.dual_worm.mesh_damping",
        p.mesh_damping,
        "N m s/rad",
    )?;
    each_positive(
        file,
        "plant.dual_worm.link_stiffness",
        &p.link_stiffness,
        "N m/rad",
    )?;
    for (i, c) in p.link_damping.iter().enumerate() {
        non_negative(
            file,
            &format!("plant.dual_worm.link_damping[{i}]"),
            *c,
            "N m s/rad",
        )?;
    }
    positive(
        file,
        "plant.dual_worm.rigid_link_stiffness",
        p.rigid_link_stiffness,
        "N m/rad",
    )?;
    if !(p.substep_hz.is_finite() && (1_000.0..=1_000_000.0).contains(&p.substep_hz)) {
        return Err(invalid(
            file,
            "plant.dual_worm.substep_hz",
            p.substep_hz,
            "must be 1000..=1000000 Hz (the contact is stiff: use tens of kHz)",
        ));
    }
    let m = &p.motor;
    positive(
        file,
        "plant.dual_worm.motor.torque_constant",
        m.torque_constant,
        "N m/A",
    )?;
    positive(
        file,
        "plant.dual_worm.motor.resistance_ohm",
        m.resistance_ohm,
        "Ohm",
    )?;
    positive(
        file,
        "plant.dual_worm.motor.inductance_h",
        m.inductance_h,
        "H",
    )?;
    positive(
        file,
        "plant.dual_worm.motor.supply_voltage_v",
        m.supply_voltage_v,
        "V",
    )?;
    positive(
        file,
        "plant.dual_worm.motor.current_limit_a",
        m.current_limit_a,
        "A",
    )?;
    non_negative(
        file,
        "plant.dual_worm.motor.current_kp",
        m.current_kp,
        "V/A",
    )?;
    non_negative(
        file,
        "plant.dual_worm.motor.current_ki",
        m.current_ki,
        "V/(A s)",
    )?;
    let s = &p.sensors;
    if !(4..=24).contains(&s.adc_bits) {
        return Err(invalid(
            file,
            "plant.dual_worm.sensors.adc_bits",
            s.adc_bits,
            "must be 4..=24 bits",
        ));
    }
    positive(
        file,
        "plant.dual_worm.sensors.torque_full_scale",
        s.torque_full_scale,
        "N m",
    )?;
    non_negative(
        file,
        "plant.dual_worm.sensors.torque_noise",
        s.torque_noise,
        "N m",
    )?;
    positive(
        file,
        "plant.dual_worm.sensors.current_full_scale",
        s.current_full_scale,
        "A",
    )?;
    non_negative(
        file,
        "plant.dual_worm.sensors.current_noise",
        s.current_noise,
        "A",
    )?;
    positive(
        file,
        "plant.dual_worm.sensors.force_full_scale",
        s.force_full_scale,
        "N",
    )?;
    non_negative(
        file,
        "plant.dual_worm.sensors.force_noise",
        s.force_noise,
        "N",
    )?;
    Ok(())
}
