//! The law registry: resolves the scenario's `controller.law` to its constructor (the table is
//! `laws::LAWS`), builds the law from its own `[law]` table and the controller's nominal arm,
//! and checks that the law fits the rest of the scenario (the plant takes what the law
//! commands; a law that tracks a time reference has one). Errors have the scenarios crate's
//! one-line shape, naming the file and the field.

use super::{ControlLaw, DemandKind, LAWS};
use arm_model::Arm;
use scenarios::checks::invalid;
use scenarios::{Scenario, ScenarioError, TrajectoryConfig};

/// Builds a law from the scenario (its `[law]` table) on the controller's nominal arm; `file`
/// names the scenario in messages.
pub type Constructor = fn(&Scenario, &Arm, &str) -> Result<Box<dyn ControlLaw>, ScenarioError>;

/// The names the registry knows, for messages.
pub fn names() -> Vec<&'static str> {
    LAWS.iter().map(|(n, _)| *n).collect()
}

/// The law scenario `s` names, built and checked against the scenario.
pub fn build(s: &Scenario, file: &str) -> Result<Box<dyn ControlLaw>, ScenarioError> {
    let (_, make) = LAWS
        .iter()
        .find(|(n, _)| *n == s.controller.law)
        .ok_or_else(|| {
            invalid(
                file,
                "controller.law",
                format!("{:?}", s.controller.law),
                &format!("is not a known law; the laws are: {}", names().join(", ")),
            )
        })?;
    let arm = Arm::new(&s.arm);
    let law = make(s, &arm, file)?;
    fits(law.as_ref(), s, file)?;
    Ok(law)
}

/// The law against the plant (what it takes) and the trajectory (what the law follows).
fn fits(law: &dyn ControlLaw, s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    let name = law.name();
    match (law.demand_kind(), s.plant.model.worm_driven()) {
        (DemandKind::MotorTorque, false) => {
            return Err(invalid(
                file,
                "plant.model",
                format!("{:?}", s.plant.model),
                &format!("law = \"{name}\" commands worm motor torques: use model = \"dual_worm_arm\" or \"single_worm_arm\""),
            ))
        }
        (DemandKind::JointTorque, true) => {
            return Err(invalid(
                file,
                "controller.law",
                format!("{name:?}"),
                "the worm-driven plants take worm motor torques: choose a law that commands them (e.g. \"reedman_guided\")",
            ))
        }
        (DemandKind::MotorTorque, true) if s.safety.limits.motor_torque_max.is_none() => {
            return Err(invalid(
                file,
                "safety.limits.motor_torque_max",
                "missing",
                &format!("law = \"{name}\" commands worm motor torques: the watchdog needs their limit (N m at the worm; tau_max bounds joint torques only)"),
            ))
        }
        _ => {}
    }
    let timed = matches!(&s.trajectory, Some(t) if !matches!(t, TrajectoryConfig::GuidedCircle(_)));
    if law.tracks_reference() && !timed {
        return Err(invalid(
            file,
            "trajectory",
            if s.trajectory.is_some() { "guided_circle" } else { "missing" },
            &format!("law = \"{name}\" tracks a time reference: give a [trajectory] (a guided_circle is advanced by the user's force, not by time)"),
        ));
    }
    Ok(())
}

/// The law of scenario `s` with a measurement to step it on (the plant's start pose with
/// joint rates `dq`, at scenario time `t_s`) and the time reference then (`None` without
/// one): what the law benchmarks time. `None` if the law cannot be built.
pub fn probe(
    s: &Scenario,
    t_s: f64,
    dq: arm_model::Vec2,
) -> Option<(
    Box<dyn ControlLaw>,
    super::Measurement,
    Option<crate::trajectory::Reference>,
)> {
    let law = build(s, &s.name).ok()?;
    let mut trajectory = s
        .trajectory
        .as_ref()
        .and_then(crate::trajectory::Trajectory::from_config);
    let m = super::Measurement {
        t_s,
        q: arm_model::Vec2::new(s.plant.initial_q[0], s.plant.initial_q[1]),
        dq,
        tau_act: arm_model::Vec2::zeros(),
        motor_current: [0.0; 4],
        handle_force: arm_model::Vec2::zeros(),
        deadman_closed: false,
    };
    let reference = trajectory.as_mut().map(|t| t.sample(t_s));
    Some((law, m, reference))
}
