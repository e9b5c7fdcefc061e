//! Validation of the keys of `[plant]` every plant has, and of the pairing of the plant's
//! command interface with `[controller.actuator]`. The model's own keys are checked by the
//! plant emulator's registry (`plant_emulator::registry::validate`).

use crate::checks::invalid;
use crate::error::ScenarioError;
use crate::law_config::ActuatorConfig;
use crate::schema::{PlantConfig, PlantModel, Scenario};

pub(crate) fn validate_plant(
    p: &PlantConfig,
    file: &str,
    period_s: f64,
) -> Result<(), ScenarioError> {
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
    if p.command_timeout_periods.is_some() {
        return Err(crate::safety_config::retired(
            file,
            "plant.command_timeout_periods",
            "plant.command_timeout_s",
        ));
    }
    // Three periods: a command late by a period or two is jitter, not a silent controller.
    crate::safety_config::check_time(
        file,
        "plant.command_timeout_s",
        p.command_timeout_s(),
        3.0 * period_s,
        crate::safety_config::MAX_WATCH_TIME_S,
        "3 periods",
    )?;
    Ok(())
}

/// The pairing of the plant's command interface with `[controller.actuator]`, which needs only
/// the model (the model's own tables are the plant emulator's registry's to check).
pub(crate) fn validate_plant_interface(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let p = &s.plant;
    let takes_currents = matches!(s.controller.actuator, ActuatorConfig::MotorCurrent { .. });
    match p.model {
        PlantModel::MicroboxRig => {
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
}
