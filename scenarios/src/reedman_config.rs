//! The settings tables of paper 000 (Reedman & Bouazza-Marouf, the actively constrained
//! dual-worm arm): the dual-worm plant (`[plant.dual_worm]`), the virtual operator
//! (`[plant.operator]`), the guided-motion law (`[controller.reedman]`), the predefined path
//! (`[trajectory] kind = "guided_circle"`), and their validation (every message names the
//! file, the field and what is allowed).

use crate::checks::{invalid, non_negative, positive};
use crate::error::ScenarioError;
use arm_model::Elbow;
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

/// How the virtual operator chooses the direction of the push.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PushRule {
    /// Along the pointer the controller publishes (a trained user, or the paper's handle).
    Pointer,
    /// Along the path tangent at the nearest path point (what an untrained user does).
    Tangent,
    /// Against the path tangent.
    Against,
    /// Along `fixed_direction`.
    Fixed,
}

/// `[plant.operator]`: the virtual person at the handle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorConfig {
    /// Direction rule.
    pub push: PushRule,
    /// The direction for `push = "fixed"` (any length; normalised).
    #[serde(default)]
    pub fixed_direction: Option<[f64; 2]>,
    /// Force magnitude keyframes `[t_s, newtons]`, linear in between, held after the last.
    pub force_profile: Vec<[f64; 2]>,
    /// Release / re-grip intervals `[t_release_s, t_regrip_s]`: the push ramps down over
    /// `release_ramp_s`, then the dead-man switch opens; at t_regrip it closes and the push
    /// ramps back up over the same time.
    #[serde(default)]
    pub releases: Vec<[f64; 2]>,
    /// How long a hand takes to relax or to build up its push (s).
    pub release_ramp_s: f64,
    /// Time constant with which the push direction turns toward the rule's direction (s).
    pub turn_time_constant_s: f64,
    /// Direction at t = 0 (default: the rule's direction at once).
    #[serde(default)]
    pub initial_direction: Option<[f64; 2]>,
}

/// `[trajectory] kind = "guided_circle"` (000 §1.2 (c)): the predefined path P(s), a circle
/// whose arc-length parameter s is advanced by the user's force, not by time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuidedCircleConfig {
    /// Centre (m).
    pub center: [f64; 2],
    /// Radius (m); the paper's 50 mm diameter is 0.025.
    pub radius: f64,
    /// Polar angle of the start point about the centre (rad, from +x, CCW).
    pub start_angle: f64,
    /// Sense of travel: counter-clockwise if true.
    pub counter_clockwise: bool,
}

/// PID gains of one unwinding mode, per joint: 000 eqs. (15), (17), (19), (21)
/// (K_d of the notation list is K_v of the equations, erratum 000-10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnwindingGains {
    /// K_p (1/s^2), joints 1 and 2.
    pub kp: [f64; 2],
    /// K_v (1/s).
    pub kv: [f64; 2],
    /// K_i (1/s^3).
    pub ki: [f64; 2],
}

/// `[controller.reedman]`: the guided-motion law of paper 000.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReedmanConfig {
    /// F_u,min of eq. (2): below it no motion (N).
    pub f_u_min: f64,
    /// F_u,max of eq. (2): full speed from it on (N).
    pub f_u_max: f64,
    /// V_d,max of eq. (2): top tip speed (m/s).
    pub v_d_max: f64,
    /// The maximum allowable force: above it an alarm event (N).
    pub f_u_alarm: f64,
    /// The arm holds once |F_u| falls below F_u,min + this (N), so the drives have stopped
    /// before |F_u| reaches F_u,min (and force noise cannot restart them).
    pub hold_force_margin: f64,
    /// Eq. (1) gate: a joint may start moving once sgn-matching |tau_act| exceeds this (N m).
    pub gate_open_margin: f64,
    /// Eq. (1) gate: a moving joint stops when its matching |tau_act| falls below this (N m).
    pub gate_close_margin: f64,
    /// Path acceleration limit; also the braking into joint reversal points (m/s^2).
    pub path_accel: f64,
    /// Laps of the path to run, then hold at its end.
    pub laps: f64,
    /// The constant command on the following worm, signed by the motion direction (N m).
    pub follow_torque: f64,
    /// The following worm's command ramps up to `follow_torque` over this time after start-up
    /// and after every mode change (s); 0 = a step.
    pub follow_ramp_s: f64,
    /// The nominal K_t that turns measured armature currents into motor torques (N m/A).
    pub torque_constant: f64,
    /// Limit on every commanded motor torque (N m).
    pub max_motor_torque: f64,
    /// IK branch of the path.
    pub elbow: Elbow,
    /// `true`: the single-worm baseline law (one worm per joint, on `motor[0]` / `motor[2]`).
    #[serde(default)]
    pub single_worm: bool,
    /// The controller's Table 3 (its model; may differ from the plant's).
    pub model: WormJointTable,
    /// Gains of alpha-unwinding, eqs. (15) and (19).
    pub alpha: UnwindingGains,
    /// Gains of beta-unwinding, eqs. (17) and (21).
    pub beta: UnwindingGains,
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

/// Checks `[plant.operator]`.
pub fn validate_operator(o: &OperatorConfig, file: &str) -> Result<(), ScenarioError> {
    if o.push == PushRule::Fixed {
        match o.fixed_direction {
            Some(d) if d.iter().all(|v| v.is_finite()) && d[0].hypot(d[1]) > 1e-9 => {}
            other => {
                return Err(invalid(
                    file,
                    "plant.operator.fixed_direction",
                    format!("{other:?}"),
                    "push = \"fixed\" needs fixed_direction = [x, y], finite and not zero",
                ))
            }
        }
    }
    if o.force_profile.is_empty() {
        return Err(invalid(
            file,
            "plant.operator.force_profile",
            "[]",
            "needs at least one [t_s, newtons] keyframe",
        ));
    }
    let mut last_t = f64::NEG_INFINITY;
    for (i, k) in o.force_profile.iter().enumerate() {
        let (t, f) = (k[0], k[1]);
        if !(t.is_finite() && t >= 0.0 && t > last_t) {
            return Err(invalid(
                file,
                &format!("plant.operator.force_profile[{i}][0]"),
                t,
                "times must be finite, >= 0 and increasing",
            ));
        }
        if !(f.is_finite() && (0.0..=500.0).contains(&f)) {
            return Err(invalid(
                file,
                &format!("plant.operator.force_profile[{i}][1]"),
                f,
                "must be 0..=500 N",
            ));
        }
        last_t = t;
    }
    let mut last_end = f64::NEG_INFINITY;
    for (i, r) in o.releases.iter().enumerate() {
        if !(r[0].is_finite() && r[1].is_finite() && r[0] >= 0.0 && r[1] > r[0] && r[0] > last_end)
        {
            return Err(invalid(
                file,
                &format!("plant.operator.releases[{i}]"),
                format!("{r:?}"),
                "must be [t_release, t_regrip] with 0 <= t_release < t_regrip, after the previous interval",
            ));
        }
        last_end = r[1];
    }
    non_negative(file, "plant.operator.release_ramp_s", o.release_ramp_s, "s")?;
    non_negative(
        file,
        "plant.operator.turn_time_constant_s",
        o.turn_time_constant_s,
        "s",
    )?;
    if let Some(d) = o.initial_direction {
        if !(d.iter().all(|v| v.is_finite()) && d[0].hypot(d[1]) > 1e-9) {
            return Err(invalid(
                file,
                "plant.operator.initial_direction",
                format!("{d:?}"),
                "must be finite and not zero",
            ));
        }
    }
    Ok(())
}

/// Checks `[trajectory] kind = "guided_circle"`.
pub fn validate_guided_circle(c: &GuidedCircleConfig, file: &str) -> Result<(), ScenarioError> {
    if !c.center.iter().all(|v| v.is_finite()) {
        return Err(invalid(
            file,
            "trajectory.center",
            format!("{:?}", c.center),
            "must be finite (m)",
        ));
    }
    positive(file, "trajectory.radius", c.radius, "m")?;
    if !c.start_angle.is_finite() {
        return Err(invalid(
            file,
            "trajectory.start_angle",
            c.start_angle,
            "must be finite (rad)",
        ));
    }
    Ok(())
}

/// Checks that the whole circle lies inside the arm's reach annulus |l1 - l2| <= r <= l1 + l2
/// (SEEDS-SPEC §0.3), with a margin away from the singular boundary.
pub fn validate_guided_circle_reach(
    c: &GuidedCircleConfig,
    l1: f64,
    l2: f64,
    file: &str,
) -> Result<(), ScenarioError> {
    let d = c.center[0].hypot(c.center[1]);
    let (r_min, r_max) = ((l1 - l2).abs(), l1 + l2);
    let margin = 1e-3;
    if d - c.radius < r_min + margin || d + c.radius > r_max - margin {
        return Err(invalid(
            file,
            "trajectory.center",
            format!("{:?} (radius {})", c.center, c.radius),
            &format!(
                "the circle spans r = {:.4}..{:.4} m from the base; the arm reaches {r_min:.4}..{r_max:.4} m (keep 1 mm inside)",
                d - c.radius,
                d + c.radius
            ),
        ));
    }
    Ok(())
}

fn gains(file: &str, at: &str, g: &UnwindingGains) -> Result<(), ScenarioError> {
    for j in 0..2 {
        positive(file, &format!("{at}.kp[{j}]"), g.kp[j], "1/s^2")?;
        positive(file, &format!("{at}.kv[{j}]"), g.kv[j], "1/s")?;
        non_negative(file, &format!("{at}.ki[{j}]"), g.ki[j], "1/s^3")?;
        // Routh-Hurwitz of s^3 + Kv s^2 + Kp s + Ki (SEEDS-SPEC §1.2 (e)).
        if g.kv[j] * g.kp[j] <= g.ki[j] {
            return Err(invalid(
                file,
                &format!("{at}.ki[{j}]"),
                g.ki[j],
                &format!("must be below kv * kp = {} for a stable error loop (Routh-Hurwitz, SEEDS-SPEC §1.2 (e))", g.kv[j] * g.kp[j]),
            ));
        }
    }
    Ok(())
}

/// Checks `[controller.reedman]`.
pub fn validate_reedman(c: &ReedmanConfig, file: &str) -> Result<(), ScenarioError> {
    let at = "controller.reedman";
    positive(file, &format!("{at}.f_u_min"), c.f_u_min, "N")?;
    if !(c.f_u_max.is_finite() && c.f_u_max > c.f_u_min) {
        return Err(invalid(
            file,
            &format!("{at}.f_u_max"),
            c.f_u_max,
            &format!("must be finite and > f_u_min = {}", c.f_u_min),
        ));
    }
    positive(file, &format!("{at}.v_d_max"), c.v_d_max, "m/s")?;
    if c.v_d_max > 0.06 {
        return Err(invalid(file, &format!("{at}.v_d_max"), c.v_d_max, "must be <= 0.06 m/s: the 2 r/min joints cap the tip speed near 60 mm/s (SEEDS-SPEC §1.3)"));
    }
    if !(c.f_u_alarm.is_finite() && c.f_u_alarm >= c.f_u_max) {
        return Err(invalid(
            file,
            &format!("{at}.f_u_alarm"),
            c.f_u_alarm,
            &format!("must be >= f_u_max = {}", c.f_u_max),
        ));
    }
    non_negative(
        file,
        &format!("{at}.hold_force_margin"),
        c.hold_force_margin,
        "N",
    )?;
    positive(
        file,
        &format!("{at}.gate_close_margin"),
        c.gate_close_margin,
        "N m",
    )?;
    if !(c.gate_open_margin.is_finite() && c.gate_open_margin >= c.gate_close_margin) {
        return Err(invalid(
            file,
            &format!("{at}.gate_open_margin"),
            c.gate_open_margin,
            &format!("must be >= gate_close_margin = {}", c.gate_close_margin),
        ));
    }
    positive(file, &format!("{at}.path_accel"), c.path_accel, "m/s^2")?;
    if !(c.laps.is_finite() && c.laps > 0.0 && c.laps <= 100.0) {
        return Err(invalid(
            file,
            &format!("{at}.laps"),
            c.laps,
            "must be in (0, 100]",
        ));
    }
    non_negative(file, &format!("{at}.follow_torque"), c.follow_torque, "N m")?;
    non_negative(file, &format!("{at}.follow_ramp_s"), c.follow_ramp_s, "s")?;
    positive(
        file,
        &format!("{at}.torque_constant"),
        c.torque_constant,
        "N m/A",
    )?;
    positive(
        file,
        &format!("{at}.max_motor_torque"),
        c.max_motor_torque,
        "N m",
    )?;
    if c.follow_torque > c.max_motor_torque {
        return Err(invalid(
            file,
            &format!("{at}.follow_torque"),
            c.follow_torque,
            &format!("must be <= max_motor_torque = {}", c.max_motor_torque),
        ));
    }
    validate_worm_table(&c.model, file, &format!("{at}.model"))?;
    gains(file, &format!("{at}.alpha"), &c.alpha)?;
    gains(file, &format!("{at}.beta"), &c.beta)?;
    Ok(())
}

/// The cross checks of a paper-000 scenario: the guided-motion law, the dual-worm plant and
/// the guided circle belong together, and each needs its table.
pub(crate) fn validate_scenario(
    s: &crate::schema::Scenario,
    file: &str,
) -> Result<(), ScenarioError> {
    use crate::schema::{LawKind, PlantModel, TrajectoryConfig};
    let guided_law = s.controller.law == LawKind::ReedmanGuided;
    let worm_plant = matches!(
        s.plant.model,
        PlantModel::DualWormArm | PlantModel::SingleWormArm
    );
    let circle = match &s.trajectory {
        TrajectoryConfig::GuidedCircle(c) => Some(c),
        _ => None,
    };
    if !(guided_law || worm_plant || circle.is_some()) {
        return Ok(());
    }
    let Some(circle) = circle else {
        return Err(invalid(
            file,
            "trajectory.kind",
            "not guided_circle",
            "law = \"reedman_guided\" and the worm-driven plants follow a predefined path: use kind = \"guided_circle\"",
        ));
    };
    validate_guided_circle(circle, file)?;
    let links = &s.arm.link;
    if let (Some(l1), Some(l2)) = (links.first(), links.get(1)) {
        validate_guided_circle_reach(circle, l1.length, l2.length, file)?;
    }
    if !guided_law {
        return Err(invalid(
            file,
            "controller.law",
            format!("{:?}", s.controller.law),
            "the guided circle and the worm-driven plants need law = \"reedman_guided\" (the path advances with the user's force)",
        ));
    }
    let c = s.controller.reedman.as_ref().ok_or_else(|| {
        invalid(
            file,
            "controller.reedman",
            "missing",
            "law = \"reedman_guided\" needs a [controller.reedman] table (f_u_min, f_u_max, v_d_max, ..., model, alpha, beta)",
        )
    })?;
    validate_reedman(c, file)?;
    if !worm_plant {
        return Err(invalid(
            file,
            "plant.model",
            format!("{:?}", s.plant.model),
            "law = \"reedman_guided\" commands worm motor torques: use model = \"dual_worm_arm\" or \"single_worm_arm\"",
        ));
    }
    let single = s.plant.model == PlantModel::SingleWormArm;
    if c.single_worm != single {
        return Err(invalid(
            file,
            "controller.reedman.single_worm",
            c.single_worm,
            if single {
                "must be true on model = \"single_worm_arm\" (one worm per joint)"
            } else {
                "must be false on model = \"dual_worm_arm\" (set it true only for the single-worm baseline)"
            },
        ));
    }
    let p = s.plant.dual_worm.as_ref().ok_or_else(|| {
        invalid(file, "plant.dual_worm", "missing", "the worm-driven plants need a [plant.dual_worm] table (joint, backlash, contact, compliance, motor, sensors)")
    })?;
    validate_dual_worm_plant(p, file)?;
    let o = s.plant.operator.as_ref().ok_or_else(|| {
        invalid(file, "plant.operator", "missing", "the worm-driven plants need a [plant.operator] table: the virtual person at the handle")
    })?;
    validate_operator(o, file)?;
    if s.timing.duration_s.is_none() {
        return Err(invalid(
            file,
            "timing.duration_s",
            "missing",
            "a guided path has no length in time (the user sets the pace): give the run length in s",
        ));
    }
    // The arm must start on the path (the law starts at the nearest path point).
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

#[cfg(test)]
mod tests {
    use crate::{Scenario, ScenarioError};
    use std::path::Path;

    fn with(replace: &str, by: &str) -> Result<Scenario, ScenarioError> {
        let text = crate::builtin_scenario("reedman-pointer").unwrap();
        assert!(
            text.contains(replace),
            "reedman-pointer.toml has no `{replace}`"
        );
        Scenario::from_toml_str(&text.replacen(replace, by, 1), "bad.toml", Path::new("."))
    }

    fn err(replace: &str, by: &str) -> String {
        with(replace, by).unwrap_err().to_string()
    }

    #[test]
    fn the_shipped_paper_000_scenarios_load_and_round_trip() {
        for name in ["reedman-pointer", "reedman-tangent", "reedman-single-worm"] {
            let s = Scenario::builtin(name).unwrap();
            let back = Scenario::from_toml_str(
                &s.to_toml_string().unwrap(),
                "resolved.toml",
                Path::new("."),
            )
            .unwrap();
            assert_eq!(s, back, "{name}");
        }
    }

    #[test]
    fn a_worm_that_would_not_self_lock_is_refused_by_name() {
        let e = err(
            "mu_dynamic = [0.10, 0.14]\nepsilon",
            "mu_dynamic = [0.05, 0.14]\nepsilon",
        );
        assert!(
            e.contains("bad.toml")
                && e.contains("controller.reedman.model.mu_dynamic[0]")
                && e.contains("self-lock"),
            "{e}"
        );
    }

    #[test]
    fn the_gate_margins_and_force_band_are_checked() {
        let e = err("gate_open_margin = 0.4", "gate_open_margin = 0.1");
        assert!(e.contains("controller.reedman.gate_open_margin"), "{e}");
        let e = err("f_u_max = 15.0", "f_u_max = 4.0");
        assert!(
            e.contains("controller.reedman.f_u_max") && e.contains("f_u_min"),
            "{e}"
        );
        let e = err("ki = [2000.0, 2000.0]", "ki = [90000.0, 2000.0]");
        assert!(
            e.contains("controller.reedman.alpha.ki[0]") && e.contains("Routh"),
            "{e}"
        );
    }

    #[test]
    fn the_law_plant_and_path_must_belong_together() {
        let e = err("model = \"dual_worm_arm\"", "model = \"rigid_arm\"");
        assert!(
            e.contains("plant.model") && e.contains("dual_worm_arm"),
            "{e}"
        );
        let e = err("single_worm = false", "single_worm = true");
        assert!(e.contains("controller.reedman.single_worm"), "{e}");
        let e = err("duration_s = 60.0", "# no duration");
        assert!(e.contains("timing.duration_s"), "{e}");
        let e = err(
            "initial_q = [-0.4474627493818575, 1.4657681874647324]",
            "initial_q = [-0.40, 1.4657681874647324]",
        );
        assert!(
            e.contains("plant.initial_q") && e.contains("off the guided circle"),
            "{e}"
        );
        let e = err("center = [0.60, 0.15]", "center = [0.85, 0.15]");
        assert!(
            e.contains("trajectory.center") && e.contains("reaches"),
            "{e}"
        );
    }

    #[test]
    fn the_operator_script_is_checked() {
        let e = err("push = \"pointer\"", "push = \"fixed\"");
        assert!(e.contains("plant.operator.fixed_direction"), "{e}");
        let e = err("releases = [[20.0, 22.0]]", "releases = [[20.0, 19.0]]");
        assert!(e.contains("plant.operator.releases[0]"), "{e}");
        let e = err(
            "force_profile = [[0.0, 0.0], [0.5, 0.0]",
            "force_profile = [[0.0, 0.0], [0.0, 0.0]",
        );
        assert!(e.contains("plant.operator.force_profile[1][0]"), "{e}");
        let e = err("substep_hz = 50000.0", "substep_hz = 10.0");
        assert!(e.contains("plant.dual_worm.substep_hz"), "{e}");
    }
}
