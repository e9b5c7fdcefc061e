//! Scenarios: the schema of a scenario file, its validation with messages that name the file
//! and the field, the resolution of the arm it names, and the scenario files shipped in
//! `scenarios/` (embedded, so `armloop run` works from any directory).
//!
//! DESIGN.md lists `scenarios/` as a folder of TOML files; the schema lives beside them in this
//! small crate because the controller, the plant emulator and the launcher must all read the
//! very same file the very same way.

mod builtin;
mod checks;
mod error;
mod law_config;
mod plant_parts;
mod reedman_config;
mod safety_config;
mod schema;
mod trajectory_config;
mod validate;
mod validate_parts;

pub use builtin::{
    builtin_arm, builtin_scenario, BUILTIN_ARMS, BUILTIN_SCENARIOS, DEFAULT_SCENARIO,
};
pub use error::ScenarioError;
pub use law_config::{
    ActuatorConfig, CartesianForm, CtPdConfig, CtPidConfig, DisturbanceConfig, Method2Config,
    Method3Config, WobNominal,
};
pub use plant_parts::{AngleFrame, DriveKind, FrictionConfig, MotorConfig, NoiseConfig};
pub use reedman_config::{
    validate_dual_worm_plant, validate_guided_circle, validate_guided_circle_reach,
    validate_operator, validate_reedman, validate_worm_table, DualWormPlantConfig,
    DualWormSensorConfig, GuidedCircleConfig, OperatorConfig, PushRule, ReedmanConfig,
    UnwindingGains, WormJointTable, WormMotorConfig,
};
pub use safety_config::{DeadlineConfig, HandleConfig, LimitsConfig, DEFAULT_SENSOR_STALE_NS};
pub use schema::{
    ControllerConfig, LawKind, Method1Config, PlantConfig, PlantModel, RtSection, SafetyConfig,
    Scenario, TimingConfig, TrajectoryConfig, TriggerMode, VelocityEstimatorConfig,
    MIN_DEFAULT_COMMAND_TIMEOUT_NS,
};
pub use trajectory_config::{MatsuokaConfig, SureshCircleConfig, XyStepsConfig, MAX_STEP_TARGETS};
