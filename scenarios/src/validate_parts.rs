//! Validation of the laws, trajectories and plant parts of papers 001 and 002 (Methods 2/3,
//! CT PID/PD, XY steps, Suresh circle, Matsuoka, friction, disturbance, motors, noise), the
//! law/plant/actuator consistency checks, and the one frame-B-to-A conversion of file angles.

use crate::checks::{invalid, non_negative, positive};
use crate::error::ScenarioError;
use crate::law_config::{ActuatorConfig, DisturbanceConfig};
use crate::plant_parts::AngleFrame;
use crate::schema::{
    ControllerConfig, LawKind, Method1Config, PlantModel, Scenario, TrajectoryConfig,
    VelocityEstimatorConfig,
};
use crate::trajectory_config::MAX_STEP_TARGETS;
use arm_model::{frame_b_to_a, Vec2};

fn all_non_negative(file: &str, field: &str, v: &[f64], unit: &str) -> Result<(), ScenarioError> {
    for (i, x) in v.iter().enumerate() {
        non_negative(file, &format!("{field}[{i}]"), *x, unit)?;
    }
    Ok(())
}

fn all_finite(file: &str, field: &str, v: &[f64], unit: &str) -> Result<(), ScenarioError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(invalid(
            file,
            field,
            format!("{v:?}"),
            &format!("must be finite ({unit})"),
        ))
    }
}

/// Converts every angle written in frame B to frame A (SEEDS-SPEC §0.1), once, at load.
pub(crate) fn to_frame_a(mut s: Scenario) -> Scenario {
    if s.plant.initial_q_frame == AngleFrame::B {
        let q = frame_b_to_a(Vec2::new(s.plant.initial_q[0], s.plant.initial_q[1]));
        s.plant.initial_q = [q[0], q[1]];
        s.plant.initial_q_frame = AngleFrame::A;
    }
    if let TrajectoryConfig::Matsuoka(m) = &mut s.trajectory {
        if m.center_frame == AngleFrame::B {
            let q = frame_b_to_a(Vec2::new(m.center[0], m.center[1]));
            m.center = [q[0], q[1]];
            m.center_frame = AngleFrame::A;
        }
    }
    s
}

/// `[controller.method1]` beyond kp and kd.
pub(crate) fn method1_extras(m: &Method1Config, file: &str) -> Result<(), ScenarioError> {
    if let Some(j) = m.nominal_inertia {
        for (i, v) in j.iter().enumerate() {
            positive(
                file,
                &format!("controller.method1.nominal_inertia[{i}]"),
                *v,
                "kg m^2",
            )?;
        }
    }
    Ok(())
}

fn missing(file: &str, table: &str, law: &str, keys: &str) -> ScenarioError {
    invalid(
        file,
        &format!("controller.{table}"),
        "missing",
        &format!("law = \"{law}\" needs a [controller.{table}] table with {keys}"),
    )
}

fn validate_disturbance(
    d: &DisturbanceConfig,
    field: &str,
    file: &str,
) -> Result<(), ScenarioError> {
    all_non_negative(file, &format!("{field}.amplitude"), &d.amplitude, "N m")?;
    non_negative(
        file,
        &format!("{field}.omega_rad_s"),
        d.omega_rad_s,
        "rad/s",
    )?;
    all_finite(file, &format!("{field}.phase_rad"), &[d.phase_rad], "rad")?;
    non_negative(
        file,
        &format!("{field}.sign_smoothing_rad_s"),
        d.sign_smoothing_rad_s,
        "rad/s",
    )
}

/// The settings table of every law other than Method 1.
pub(crate) fn validate_law(c: &ControllerConfig, file: &str) -> Result<(), ScenarioError> {
    match c.law {
        LawKind::Method1 => Ok(()),
        // Checked with its path and plant in reedman_config::validate_scenario.
        LawKind::ReedmanGuided => Ok(()),
        LawKind::Method2 => {
            let m = c
                .method2
                .as_ref()
                .ok_or_else(|| missing(file, "method2", "method2", "kp and kd"))?;
            positive(file, "controller.method2.kp", m.kp, "(1/s^2)")?;
            positive(file, "controller.method2.kd", m.kd, "(1/s)")?;
            all_non_negative(
                file,
                "controller.method2.rotor_inertia",
                &m.rotor_inertia,
                "kg m^2",
            )
        }
        LawKind::Method3 => {
            let m = c.method3.as_ref().ok_or_else(|| {
                missing(file, "method3", "method3", "kp, kd, g_wob and nominal_mass")
            })?;
            positive(file, "controller.method3.kp", m.kp, "(1/s^2)")?;
            positive(file, "controller.method3.kd", m.kd, "(1/s)")?;
            positive(file, "controller.method3.g_wob", m.g_wob, "rad/s")?;
            positive(
                file,
                "controller.method3.nominal_mass",
                m.nominal_mass,
                "kg",
            )?;
            all_non_negative(
                file,
                "controller.method3.rotor_inertia",
                &m.rotor_inertia,
                "kg m^2",
            )
        }
        LawKind::CtPid => {
            let m = c
                .ct_pid
                .as_ref()
                .ok_or_else(|| missing(file, "ct_pid", "ct_pid", "kp, kv and ki"))?;
            positive(file, "controller.ct_pid.kp", m.kp, "(1/s^2)")?;
            positive(file, "controller.ct_pid.kv", m.kv, "(1/s)")?;
            non_negative(file, "controller.ct_pid.ki", m.ki, "(1/s^3)")?;
            if m.kv * m.kp <= m.ki {
                return Err(invalid(
                    file,
                    "controller.ct_pid.ki",
                    m.ki,
                    "must be < kv kp: e''' + kv e'' + kp e' + ki e = 0 is unstable otherwise (Routh)",
                ));
            }
            all_non_negative(
                file,
                "controller.ct_pid.viscous_friction",
                &m.viscous_friction,
                "N m s/rad",
            )?;
            if let Some(d) = &m.cancel_disturbance {
                validate_disturbance(d, "controller.ct_pid.cancel_disturbance", file)?;
            }
            Ok(())
        }
        LawKind::CtPdMatsuoka => {
            let m = c
                .ct_pd_matsuoka
                .as_ref()
                .ok_or_else(|| missing(file, "ct_pd_matsuoka", "ct_pd_matsuoka", "k and b"))?;
            positive(file, "controller.ct_pd_matsuoka.k", m.k, "(1/s^2)")?;
            positive(file, "controller.ct_pd_matsuoka.b", m.b, "(1/s)")?;
            all_non_negative(
                file,
                "controller.ct_pd_matsuoka.viscous_friction",
                &m.viscous_friction,
                "N m s/rad",
            )
        }
    }
}

/// The observer estimator and the actuator interface.
pub(crate) fn validate_estimator_and_actuator(
    c: &ControllerConfig,
    file: &str,
) -> Result<(), ScenarioError> {
    if let VelocityEstimatorConfig::Observer { bandwidth_hz } = c.velocity {
        positive(file, "controller.velocity.bandwidth_hz", bandwidth_hz, "Hz")?;
    }
    if let ActuatorConfig::MotorCurrent {
        torque_constant,
        gear_ratio,
    } = c.actuator
    {
        positive(
            file,
            "controller.actuator.torque_constant",
            torque_constant,
            "N m/A",
        )?;
        positive(file, "controller.actuator.gear_ratio", gear_ratio, "")?;
    }
    Ok(())
}

/// The trajectories other than the Micro-Box ellipse.
pub(crate) fn validate_trajectory(t: &TrajectoryConfig, file: &str) -> Result<(), ScenarioError> {
    match t {
        TrajectoryConfig::MicroboxEllipse { .. } => Ok(()),
        TrajectoryConfig::GuidedCircle(_) => Ok(()),
        TrajectoryConfig::XySteps(c) => {
            all_finite(file, "trajectory.start", &c.start, "m")?;
            if c.targets.is_empty() || c.targets.len() > MAX_STEP_TARGETS {
                return Err(invalid(
                    file,
                    "trajectory.targets",
                    c.targets.len(),
                    &format!("give 1..={MAX_STEP_TARGETS} targets [x, y] (m)"),
                ));
            }
            for (i, p) in c.targets.iter().enumerate() {
                all_finite(file, &format!("trajectory.targets[{i}]"), p, "m")?;
            }
            non_negative(file, "trajectory.hold_s", c.hold_s, "s")?;
            positive(file, "trajectory.dwell_s", c.dwell_s, "s")
        }
        TrajectoryConfig::SureshCircle(c) => {
            all_finite(file, "trajectory.center", &c.center, "m")?;
            positive(file, "trajectory.radius", c.radius, "m")?;
            positive(file, "trajectory.omega_rad_s", c.omega_rad_s, "rad/s")
        }
        TrajectoryConfig::Matsuoka(c) => {
            positive(file, "trajectory.tau1", c.tau1, "s")?;
            positive(file, "trajectory.tau2", c.tau2, "s")?;
            non_negative(file, "trajectory.beta", c.beta, "")?;
            non_negative(file, "trajectory.inhibition", c.inhibition, "")?;
            all_finite(file, "trajectory.c", &[c.c], "")?;
            all_finite(file, "trajectory.x0", &c.x0, "")?;
            all_finite(file, "trajectory.center", &c.center, "rad")?;
            all_finite(file, "trajectory.gain", &c.gain, "rad")?;
            if !(c.step_s.is_finite() && c.step_s > 0.0 && c.step_s <= 0.01) {
                return Err(invalid(
                    file,
                    "trajectory.step_s",
                    c.step_s,
                    "must be in (0, 0.01] s",
                ));
            }
            positive(file, "trajectory.duration_s", c.duration_s, "s")
        }
    }
}

/// Friction, disturbance, motors, noise, and the law/plant/actuator pairing.
pub(crate) fn validate_plant_parts(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let p = &s.plant;
    if let Some(f) = &p.friction {
        all_non_negative(file, "plant.friction.viscous", &f.viscous, "N m s/rad")?;
        all_non_negative(file, "plant.friction.coulomb", &f.coulomb, "N m")?;
        positive(
            file,
            "plant.friction.coulomb_smoothing_rad_s",
            f.coulomb_smoothing_rad_s,
            "rad/s",
        )?;
    }
    if let Some(d) = &p.disturbance {
        validate_disturbance(d, "plant.disturbance", file)?;
    }
    if let Some(n) = &p.noise {
        all_non_negative(file, "plant.noise.q_std_rad", &n.q_std_rad, "rad")?;
        all_non_negative(file, "plant.noise.dq_std_rad_s", &n.dq_std_rad_s, "rad/s")?;
        non_negative(file, "plant.noise.current_std_a", n.current_std_a, "A")?;
    }
    if let Some(m) = &p.motors {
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
    }
    let takes_currents = matches!(s.controller.actuator, ActuatorConfig::MotorCurrent { .. });
    match p.model {
        PlantModel::MicroboxRig => {
            if p.motors.is_none() {
                return Err(invalid(
                    file,
                    "plant.motors",
                    "missing",
                    "model = \"microbox_rig\" needs a [plant.motors] table (torque_constant, gear_ratio, rotor_inertia, resistance_ohm, supply_voltage_v, current_limit_a, dac_bits, dac_full_scale_a)",
                ));
            }
            if !takes_currents {
                return Err(invalid(
                    file,
                    "controller.actuator.command",
                    "joint_torque",
                    "the microbox_rig plant takes motor currents: set [controller.actuator] command = \"motor_current\" with torque_constant and gear_ratio",
                ));
            }
        }
        // Checked with the law in reedman_config::validate_scenario (motor torques).
        PlantModel::DualWormArm | PlantModel::SingleWormArm => {}
        PlantModel::RigidArm => {
            if takes_currents {
                return Err(invalid(
                    file,
                    "controller.actuator.command",
                    "motor_current",
                    "the rigid_arm plant takes joint torques: use command = \"joint_torque\" (or model = \"microbox_rig\")",
                ));
            }
        }
    }
    if s.controller.velocity == VelocityEstimatorConfig::Measured && !p.velocity_sensor {
        return Err(invalid(
            file,
            "controller.velocity.estimator",
            "measured",
            "needs a plant that measures velocity: set [plant] velocity_sensor = true, or choose backward_difference, filtered_difference or observer",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::{AngleFrame, Scenario, TrajectoryConfig, BUILTIN_SCENARIOS};
    use std::path::Path;

    #[test]
    fn every_builtin_scenario_loads_and_round_trips() {
        for (name, _) in BUILTIN_SCENARIOS {
            let s = Scenario::builtin(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            let text = s.to_toml_string().unwrap();
            let back = Scenario::from_toml_str(&text, "resolved.toml", Path::new(".")).unwrap();
            assert_eq!(s, back, "{name}");
        }
    }

    #[test]
    fn frame_b_angles_are_converted_to_frame_a_once_on_load() {
        let s = Scenario::builtin("suresh-matsuoka").unwrap();
        assert_eq!(s.plant.initial_q_frame, AngleFrame::A);
        assert!((s.plant.initial_q[0] - (0.45 - core::f64::consts::FRAC_PI_2)).abs() < 1e-15);
        assert_eq!(s.plant.initial_q[1], 0.25);
        let TrajectoryConfig::Matsuoka(m) = &s.trajectory else {
            panic!("not a Matsuoka trajectory")
        };
        assert_eq!(m.center_frame, AngleFrame::A);
        assert!((m.center[0] + core::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    fn suresh_with(replace: &str, by: &str) -> String {
        let text = crate::builtin_scenario("suresh-pid").unwrap();
        assert!(text.contains(replace), "suresh-pid.toml has no `{replace}`");
        match Scenario::from_toml_str(&text.replacen(replace, by, 1), "bad.toml", Path::new(".")) {
            Ok(_) => panic!("`{by}` was accepted"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn an_unstable_pid_is_refused_with_the_routh_condition() {
        let e = suresh_with("ki = 1000.0", "ki = 10000.0");
        assert!(
            e.contains("bad.toml") && e.contains("controller.ct_pid.ki") && e.contains("kv kp"),
            "{e}"
        );
    }

    #[test]
    fn a_rig_without_a_current_actuator_is_refused() {
        let text = crate::builtin_scenario("microbox-method2").unwrap();
        let start = text.find("[controller.actuator]").unwrap();
        let end = text[start..].find("[trajectory]").unwrap() + start;
        let bad = format!("{}{}", &text[..start], &text[end..]);
        let e = Scenario::from_toml_str(&bad, "bad.toml", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("controller.actuator.command") && e.contains("motor_current"),
            "{e}"
        );
    }

    #[test]
    fn a_measured_velocity_without_a_sensor_is_refused() {
        let e = suresh_with("velocity_sensor = true", "velocity_sensor = false");
        assert!(
            e.contains("controller.velocity.estimator") && e.contains("velocity_sensor"),
            "{e}"
        );
    }
}
