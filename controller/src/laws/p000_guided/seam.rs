//! 000's guided law as a [`ControlLaw`]: it reads the whole measurement (encoders, strain
//! gauges, armature currents, handle force, dead-man switch), commands the worm motors, holds
//! on the handle by itself, records its events in the controller's event log without
//! allocating, and brakes at once on a fault (the worms self-lock). Its path is its own
//! (advanced by the user's force), so it takes no time reference.

use super::{ReedmanConfig, ReedmanGuided};
use crate::laws::{
    Command, ControlLaw, Demand, DemandKind, LawContext, LawError, Measurement, StopPolicy,
};
use crate::trajectory::Reference;
use arm_model::{Arm, Elbow};
use scenarios::checks::invalid;
use scenarios::{Scenario, ScenarioError, TrajectoryConfig};

/// The guided law and its state at start (for `reset`).
#[derive(Debug)]
struct Guided {
    law: ReedmanGuided,
    start: ReedmanGuided,
    elbow: Elbow,
}

/// `law = "reedman_guided"` from the scenario's `[law]`, `[safety.handle]` and its guided
/// circle, on the nominal `arm`.
pub fn reedman_guided(
    s: &Scenario,
    arm: &Arm,
    file: &str,
) -> Result<Box<dyn ControlLaw>, ScenarioError> {
    let (c, handle) = ReedmanConfig::from_scenario(s, file)?;
    let Some(TrajectoryConfig::GuidedCircle(path)) = &s.trajectory else {
        return Err(invalid(
            file,
            "trajectory.kind",
            "not guided_circle",
            "law = \"reedman_guided\" follows a predefined path: use kind = \"guided_circle\"",
        ));
    };
    let single = s.plant.model == scenarios::PlantModel::SingleWormArm;
    if s.plant.model.worm_driven() && c.single_worm != single {
        return Err(invalid(
            file,
            "law.single_worm",
            c.single_worm,
            if single {
                "must be true on model = \"single_worm_arm\" (one worm per joint)"
            } else {
                "must be false on model = \"dual_worm_arm\" (set it true only for the single-worm baseline)"
            },
        ));
    }
    let law = ReedmanGuided::new(&c, &handle, path, arm).map_err(|e| {
        invalid(
            file,
            "trajectory.center",
            format!("{:?}", path.center),
            &format!("the guided circle is out of reach on the law's elbow branch: {e}"),
        )
    })?;
    Ok(Box::new(Guided {
        start: law.clone(),
        law,
        elbow: c.elbow,
    }))
}

impl ControlLaw for Guided {
    fn name(&self) -> &'static str {
        "reedman_guided"
    }

    fn describe(&self) -> String {
        "reedman_guided(000 eqs. (1), (2), (14)-(21), pointer)".to_string()
    }

    fn demand_kind(&self) -> DemandKind {
        DemandKind::MotorTorque
    }

    fn stop_policy(&self) -> StopPolicy {
        StopPolicy::BrakeAtOnce
    }

    fn tracks_reference(&self) -> bool {
        false
    }

    fn elbow(&self) -> Elbow {
        self.elbow
    }

    fn watches_handle(&self) -> bool {
        true
    }

    fn step(
        &mut self,
        m: &Measurement,
        _reference: Option<&Reference>,
        dt: f64,
        ctx: &mut LawContext<'_>,
    ) -> Result<Command, LawError> {
        let out = self.law.step(m, dt).map_err(LawError::PathUnreachable)?;
        let force = m.handle_force.norm();
        for (kind, reason) in out.events.list().into_iter().flatten() {
            ctx.event(kind, reason, force);
        }
        Ok(Command {
            demand: Demand::MotorTorque(out.motor),
            pointer: out.pointer,
            q_ref: out.q_ref,
            x_ref: out.x_ref,
        })
    }

    fn reset(&mut self) {
        self.law = self.start.clone();
    }
}
