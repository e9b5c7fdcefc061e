//! Paper 000's worm-driven rig as the plant emulates it (`[plant.dual_worm]`): the Table 3
//! joint values, the worm motors, the sensors, and their validation (every message names the
//! file, the field and what is allowed). The guided-motion law's own table lives with the law
//! (controller/src/laws/p000_guided); the law's model reuses [`WormJointTable`].

use crate::checks::{invalid, non_negative, positive};
use crate::error::ScenarioError;
use serde::{Deserialize, Serialize};

/// 000 Table 3: one dual-worm joint (the paper gives identical values for both joints, so one
/// table serves both). Index 0 of the pairs is the alpha worm, index 1 the beta worm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WormJointTable {
    /// J_theta: residual inertia inboard of the strain gauge (wheel + shaft + link root), kg m^2.
    pub j_theta: f64,
    /// C_ftheta: worm-wheel viscous damping (used as C_nn of eq. (3)), N m s/rad.
    pub c_theta: f64,
    /// r_theta: worm-wheel contact radius, m.
    pub r_theta: f64,
    /// J_alpha, J_beta: worm inertias (geared-motor rotor included), kg m^2.
    pub j_worm: [f64; 2],
    /// C_falpha, C_fbeta: worm viscous damping, N m s/rad.
    pub c_worm: [f64; 2],
    /// r_alpha, r_beta: worm contact radii, m.
    pub r_worm: [f64; 2],
    /// mu_s alpha, mu_s beta: static friction coefficients.
    pub mu_static: [f64; 2],
    /// mu_d alpha, mu_d beta: dynamic friction coefficients.
    pub mu_dynamic: [f64; 2],
    /// epsilon: friction constant of eqs. (6)-(7), rad/s (eps sin gamma is a joint speed).
    pub epsilon: f64,
    /// gamma: worm lead angle, rad.
    pub lead_angle: f64,
}

impl WormJointTable {
    /// The worm reduction N = r_theta / (r_worm tan gamma) of worm `w` (0 alpha, 1 beta):
    /// worm turns per wheel turn (73.39 with Table 3).
    pub fn reduction(&self, w: usize) -> f64 {
        self.r_theta / (self.r_worm[w.min(1)] * self.lead_angle.tan())
    }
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

/// Checks a Table 3 set found at `at` (e.g. "plant.dual_worm.joint").
pub fn validate_worm_table(t: &WormJointTable, file: &str, at: &str) -> Result<(), ScenarioError> {
    positive(file, &format!("{at}.j_theta"), t.j_theta, "kg m^2")?;
    non_negative(file, &format!("{at}.c_theta"), t.c_theta, "N m s/rad")?;
    positive(file, &format!("{at}.r_theta"), t.r_theta, "m")?;
    each_positive(file, &format!("{at}.j_worm"), &t.j_worm, "kg m^2")?;
    for (i, c) in t.c_worm.iter().enumerate() {
        non_negative(file, &format!("{at}.c_worm[{i}]"), *c, "N m s/rad")?;
    }
    each_positive(file, &format!("{at}.r_worm"), &t.r_worm, "m")?;
    positive(file, &format!("{at}.epsilon"), t.epsilon, "rad/s")?;
    let g = t.lead_angle;
    if !(g.is_finite() && g > 0.0 && g < 0.5) {
        return Err(invalid(
            file,
            &format!("{at}.lead_angle"),
            g,
            "must be in (0, 0.5) rad (a worm's lead angle)",
        ));
    }
    for w in 0..2 {
        let (ms, md) = (t.mu_static[w], t.mu_dynamic[w]);
        if !(md.is_finite() && md > 0.0 && md <= ms && ms.is_finite()) {
            return Err(invalid(
                file,
                &format!("{at}.mu_dynamic[{w}]"),
                md,
                &format!("must be > 0 and <= mu_static[{w}] = {ms}"),
            ));
        }
        // 000 Sec. 2.1: the joint must not be back-drivable: mu > tan(gamma) for every coefficient.
        if md <= g.tan() {
            return Err(invalid(
                file,
                &format!("{at}.mu_dynamic[{w}]"),
                md,
                &format!(
                    "must exceed tan(lead_angle) = {:.5} so the worm self-locks (000 Sec. 2.1)",
                    g.tan()
                ),
            ));
        }
        if ms.atan() + g >= std::f64::consts::FRAC_PI_2 {
            return Err(invalid(
                file,
                &format!("{at}.mu_static[{w}]"),
                ms,
                "atan(mu) + lead_angle must stay below pi/2",
            ));
        }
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
