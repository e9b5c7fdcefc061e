//! Validation of `[plant]` and its parts (friction, disturbance, motors, noise), and of the
//! pairing of the plant's command interface with `[controller.actuator]` and the estimator.

use crate::checks::{all_non_negative, invalid, non_negative, positive};
use crate::error::ScenarioError;
use crate::law_config::ActuatorConfig;
use crate::schema::{PlantConfig, PlantModel, Scenario, VelocityEstimatorConfig};

pub(crate) fn validate_plant(p: &PlantConfig, file: &str) -> Result<(), ScenarioError> {
    if !p
        .initial_q
        .iter()
        .chain(p.initial_dq.iter())
        .all(|v| v.is_finite())
    {
        return Err(invalid(
            file,
            "plant.initial_q/initial_dq",
            format!("{:?} {:?}", p.initial_q, p.initial_dq),
            "must be finite",
        ));
    }
    if !(1..=1000).contains(&p.substeps) {
        return Err(invalid(
            file,
            "plant.substeps",
            p.substeps,
            "must be 1..=1000",
        ));
    }
    if p.encoder_counts_per_rev < 4 {
        return Err(invalid(
            file,
            "plant.encoder_counts_per_rev",
            p.encoder_counts_per_rev,
            "must be >= 4 counts per revolution",
        ));
    }
    if let Some(n) = p.command_timeout_periods {
        if !(1..=1000).contains(&n) {
            return Err(invalid(
                file,
                "plant.command_timeout_periods",
                n,
                "must be 1..=1000 periods",
            ));
        }
    }
    Ok(())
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
        d.validate("plant.disturbance", file)?;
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
        // They take worm motor torques: the controller's law registry checks that the law
        // commands those (`guided_path` checks the rig's own tables).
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
        let Some(TrajectoryConfig::Matsuoka(m)) = &s.trajectory else {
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
