//! The emulated rig of paper 000 (Reedman & Bouazza-Marouf): the actively constrained
//! dual-worm arm as physics from which the paper's behaviour emerges (self-locking, backlash
//! cancelled by two worms, link compliance), its sensors, the virtual operator at the handle,
//! the single-worm baseline, and the plant-truth counters of motion against or without the
//! user. Eqs. (4)-(21) are the controller's model (controller/src/laws/reedman/), not used
//! here, so model mismatch is real.

pub mod arm;
pub mod compliance;
pub mod config;
pub mod friction;
pub mod hardware;
pub mod joint;
pub mod mesh;
pub mod motor;
pub mod operator;
pub mod operator_config;
pub mod sensors;
pub mod truth;

pub use arm::{ArmTruth, DriveKind, DualWormArm};
pub use config::{DualWormPlantConfig, DualWormSensorConfig, WormMotorConfig, WormRigConfig};
pub use hardware::{DualWormEmulator, RigSpec};
pub use operator::{HandleState, PathView, VirtualOperator};
pub use operator_config::{OperatorConfig, PushRule};
pub use truth::{MotionTruth, TruthRecorder, MOTION_EPS_RAD};

/// The registry's validator of the worm-driven models: their own keys deserialize into
/// [`WormRigConfig`] and pass its checks against the scenario.
pub fn validate(s: &scenarios::Scenario, file: &str) -> Result<(), scenarios::ScenarioError> {
    s.plant_settings::<WormRigConfig>(file)?.validate(s, file)
}

/// The worm-driven rig's own keys of scenario `s`, typed (for the paper runs that build parts
/// of the rig themselves); a wrong key names the scenario.
pub fn rig_config(s: &scenarios::Scenario) -> Result<WormRigConfig, scenarios::ScenarioError> {
    s.plant_settings(&s.name)
}

/// Edits the rig's own keys of `s` in their typed form and writes them back into its raw
/// `[plant]` table: the one way a tool changes a rig's config.
pub fn edit_rig_config(
    s: &mut scenarios::Scenario,
    edit: impl FnOnce(&mut WormRigConfig),
) -> Result<(), scenarios::ScenarioError> {
    let mut c = rig_config(s)?;
    edit(&mut c);
    s.plant.set_settings(&c)
}

#[cfg(test)]
mod physics_tests;
