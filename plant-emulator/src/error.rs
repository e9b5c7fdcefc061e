//! Typed errors of the plant emulator.

use scenarios::PlantModel;
use thiserror::Error;

/// Why the emulator or its replay could not run.
#[derive(Debug, Error)]
pub enum PlantError {
    /// The scenario or arm file is invalid.
    #[error(transparent)]
    Scenario(#[from] scenarios::ScenarioError),
    /// The arm file is invalid.
    #[error(transparent)]
    Arm(#[from] arm_model::ParamError),
    /// The scenario's plant could not be built.
    #[error(transparent)]
    Build(#[from] PlantBuildError),
    /// The driver loop failed.
    #[error(transparent)]
    Driver(#[from] hw_driver::DriverError),
    /// The real-time plumbing failed.
    #[error(transparent)]
    Rt(#[from] armloop_rt::RtError),
    /// A fault-injection flag for a backend that is not emulated (finding 12).
    #[error(transparent)]
    Injection(#[from] hw_driver::InjectionRefused),
    /// A replay input is malformed.
    #[error("{file}: {reason}")]
    Input { file: String, reason: String },
    /// An output could not be written.
    #[error("{file}: cannot write: {reason}")]
    Output { file: String, reason: String },
}

/// Why the registry could not build the plant a scenario names. `registry::validate` (with
/// the scenario's own validation) reports each of these first, with the file and the field;
/// the registry still refuses instead of building half a plant.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PlantBuildError {
    /// The model's own `[plant]` keys do not deserialize into its config type (the message
    /// names the key).
    #[error("PlantBuildError::Settings: {0}")]
    Settings(String),
    /// The model has no line in the registry.
    #[error(
        "PlantBuildError::Unregistered: plant model {0:?} has no constructor in the plant registry"
    )]
    Unregistered(PlantModel),
    /// A section the model is built from is missing.
    #[error("PlantBuildError::MissingSection: plant model {model:?} needs [{section}], which the scenario lacks")]
    MissingSection {
        /// The scenario's model.
        model: PlantModel,
        /// The missing table, e.g. `plant.motors`.
        section: &'static str,
    },
    /// A worm-driven rig shows its operator a `guided_circle` path; the scenario has none.
    #[error("PlantBuildError::MissingPath: plant model {0:?} needs a guided_circle [trajectory] to show its operator")]
    MissingPath(PlantModel),
    /// A worm-driven rig was asked of a scenario whose plant is not one.
    #[error("PlantBuildError::NotWormDriven: plant model {0:?} is not a worm-driven rig (dual_worm_arm or single_worm_arm)")]
    NotWormDriven(PlantModel),
}
