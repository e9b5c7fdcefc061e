//! Scenarios: the schema of a scenario file, its validation with messages that name the file
//! and the field, the resolution of the arm it names, and the scenario files shipped in
//! `scenarios/` (embedded, so `armloop run` works from any directory).
//!
//! DESIGN.md lists `scenarios/` as a folder of TOML files; the schema lives beside them in this
//! small crate because the controller, the plant emulator and the launcher must all read the
//! very same file the very same way.

mod builtin;
mod error;
mod schema;
mod validate;

pub use builtin::{builtin_arm, builtin_scenario, BUILTIN_ARMS, BUILTIN_SCENARIOS, DEFAULT_SCENARIO};
pub use error::ScenarioError;
pub use schema::{
    ControllerConfig, LawKind, Method1Config, PlantConfig, PlantModel, RtSection, SafetyConfig, Scenario,
    TimingConfig, TrajectoryConfig, VelocityEstimatorConfig, MIN_DEFAULT_COMMAND_TIMEOUT_NS,
};
