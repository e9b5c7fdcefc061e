//! The two drives of the rigid arm and the registry's constructors for them: joint torques
//! straight at the joints (the rigid arm), or motor currents into a DC gearmotor per joint
//! (the Micro-Box rig of 002, which needs `[plant.motors]`).

use super::RigidPlantConfig;
use super::{Drive, MicroboxRig, RigidArmPlant};
use crate::dc_motor::DcMotor;
use crate::error::PlantBuildError;
use crate::plant::EmulatedPlant;
use crate::registry::settings;
use crate::rigid_arm::RigidArm;
use arm_model::Vec2;
use hw_driver::Actuation;
use ipc_types::CommandMode;
use scenarios::{PlantModel, Scenario};

/// Joint torques (N m) applied at the joints: the rigid arm.
#[derive(Debug, Clone, Copy)]
pub struct JointTorques;

impl Drive for JointTorques {
    const MODEL: PlantModel = PlantModel::RigidArm;
    const MODE: CommandMode = CommandMode::JointTorque;
    const REFUSAL: &'static str = "the rigid-arm plant takes joint torques (mode JointTorque) only";

    fn apply(arm: &mut RigidArm, a: &Actuation) {
        arm.set_torque(Vec2::new(a.tau[0], a.tau[1]));
    }
}

/// Motor current references (A) into the joints' DC gearmotors: the Micro-Box rig.
#[derive(Debug, Clone, Copy)]
pub struct MotorCurrents;

impl Drive for MotorCurrents {
    const MODEL: PlantModel = PlantModel::MicroboxRig;
    const MODE: CommandMode = CommandMode::MotorCurrent;
    const REFUSAL: &'static str = "the Micro-Box rig takes motor currents (mode MotorCurrent) only";

    fn apply(arm: &mut RigidArm, a: &Actuation) {
        arm.set_motor_currents(Vec2::new(a.motor[0], a.motor[1]));
    }
}

/// `model = "rigid_arm"`: the scenario's arm, torques at the joints (any `[plant.motors]` is
/// not part of this plant).
pub fn rigid_arm(s: &Scenario) -> Result<Box<dyn EmulatedPlant>, PlantBuildError> {
    let p: RigidPlantConfig = settings(s)?;
    Ok(Box::new(RigidArmPlant::new(s, &p, None)))
}

/// `model = "microbox_rig"`: the scenario's arm driven by the two gearmotors of
/// `[plant.motors]`.
pub fn microbox_rig(s: &Scenario) -> Result<Box<dyn EmulatedPlant>, PlantBuildError> {
    let p: RigidPlantConfig = settings(s)?;
    let m = p.motors.as_ref().ok_or(PlantBuildError::MissingSection {
        model: PlantModel::MicroboxRig,
        section: "plant.motors",
    })?;
    Ok(Box::new(MicroboxRig::new(
        s,
        &p,
        Some([DcMotor::from_config(m); 2]),
    )))
}
