//! The settings table of 000's guided-motion law (`[law]` of `law = "reedman_guided"`), and
//! its validation, with the force band it reads from `[safety.handle]`.

use arm_model::Elbow;
use scenarios::checks::{invalid, non_negative, positive};
use scenarios::{HandleConfig, Scenario, ScenarioError, WormJointTable};
use serde::{Deserialize, Serialize};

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

/// `[law]` of `law = "reedman_guided"`: the guided-motion law of paper 000. F_u,min and the
/// maximum allowable force are `[safety.handle]`'s (one source for the law and the safety
/// limits).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReedmanConfig {
    /// F_u,max of eq. (2): full speed from it on (N).
    pub f_u_max: f64,
    /// V_d,max of eq. (2): top tip speed (m/s).
    pub v_d_max: f64,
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

impl ReedmanConfig {
/// Checks the table, with the force band of `[safety.handle]` it reads (`handle`) and the
/// watchdog's `safety.limits.motor_torque_max` (`motor_limit`, N m at the worm).
pub fn validate(
    &self,
    handle: &HandleConfig,
    motor_limit: Option<f64>,
    file: &str,
) -> Result<(), ScenarioError> {
    let c = self;
    let at = "law";
    // 000 eq. (2): F_u,min > 0 (the speed ramps from it), F_u,min < F_u,max <= the alarm.
    positive(file, "safety.handle.f_u_min", handle.f_u_min, "N")?;
    if !(c.f_u_max.is_finite() && c.f_u_max > handle.f_u_min) {
        return Err(invalid(
            file,
            &format!("{at}.f_u_max"),
            c.f_u_max,
            &format!("must be finite and > safety.handle.f_u_min = {}", handle.f_u_min),
        ));
    }
    positive(file, &format!("{at}.v_d_max"), c.v_d_max, "m/s")?;
    if c.v_d_max > 0.06 {
        return Err(invalid(file, &format!("{at}.v_d_max"), c.v_d_max, "must be <= 0.06 m/s: the 2 r/min joints cap the tip speed near 60 mm/s (SEEDS-SPEC §1.3)"));
    }
    if !(handle.f_u_alarm.is_finite() && handle.f_u_alarm >= c.f_u_max) {
        return Err(invalid(
            file,
            "safety.handle.f_u_alarm",
            handle.f_u_alarm,
            &format!("must be >= law.f_u_max = {}", c.f_u_max),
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
    if let Some(limit) = motor_limit {
        // The law's own clamp must sit within the watchdog's limit, or the watchdog brakes
        // on a command the law thinks is fine.
        if c.max_motor_torque > limit {
            return Err(invalid(
                file,
                &format!("{at}.max_motor_torque"),
                c.max_motor_torque,
                &format!("must be <= safety.limits.motor_torque_max = {limit} N m"),
            ));
        }
    }
    if c.follow_torque > c.max_motor_torque {
        return Err(invalid(
            file,
            &format!("{at}.follow_torque"),
            c.follow_torque,
            &format!("must be <= max_motor_torque = {}", c.max_motor_torque),
        ));
    }
    scenarios::validate_worm_table(&c.model, file, &format!("{at}.model"))?;
    gains(file, &format!("{at}.alpha"), &c.alpha)?;
    gains(file, &format!("{at}.beta"), &c.beta)?;
    Ok(())
}
}

impl ReedmanConfig {
    /// The law's table of scenario `s` and the force band of its `[safety.handle]`, checked
    /// (for the tools that rerun part of the law offline, and for the registry).
    pub fn from_scenario(s: &Scenario, file: &str) -> Result<(Self, HandleConfig), ScenarioError> {
        let c: Self = s.law_settings(file)?;
        let handle = s.safety.handle.ok_or_else(|| {
            invalid(
                file,
                "safety.handle",
                "missing",
                "law = \"reedman_guided\" reads F_u,min and the maximum allowable force from [safety.handle] (f_u_min, f_u_alarm)",
            )
        })?;
        c.validate(&handle, s.safety.limits.motor_torque_max, file)?;
        Ok((c, handle))
    }
}
