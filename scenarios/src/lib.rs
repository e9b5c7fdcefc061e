//! Scenarios: the schema of a scenario file, its validation with messages that name the file
//! and the field, the resolution of the arm it names, and the scenario files shipped in
//! `scenarios/` (embedded, so `armloop run` works from any directory).
//!
//! DESIGN.md lists `scenarios/` as a folder of TOML files; the schema lives beside them in this
//! small crate because the controller, the plant emulator and the launcher must all read the
//! very same file the very same way. It parses the common sections; the `[law]` table is handed
//! to the law as TOML (the controller's law registry deserializes and checks it), and the
//! model's own keys of `[plant]` to the plant (the plant emulator's registry deserializes and
//! checks them), so this crate depends on no law and no plant.

mod angle_frame;
mod builtin;
pub mod checks;
mod controller_checks;
mod error;
mod guided_path;
mod hardware_checks;
mod hardware_config;
mod law_config;
mod law_table;
mod output_config;
mod plant_checks;
mod plant_table;
mod safety_config;
mod schema;
mod trajectory_checks;
mod trajectory_config;
mod validate;
mod worm_table;

pub use angle_frame::AngleFrame;
pub use builtin::{
    builtin_arm, builtin_scenario, BUILTIN_ARMS, BUILTIN_SCENARIOS, DEFAULT_SCENARIO,
};
pub use error::ScenarioError;
pub use guided_path::{validate_guided_circle, validate_guided_circle_reach, GuidedCircleConfig};
pub use hardware_config::{
    dxl_current_limit_max_a, BackendName, DxlJointConfig, DynamixelConfig, HardwareBackend,
    HardwareTable, ReplayConfig, DXL_BAUD_RATES, KNOWN_DXL_MODELS,
};
pub use law_config::{ActuatorConfig, DisturbanceConfig};
pub use output_config::{
    OutputConfig, DEFAULT_KEEP_FILES, SERVICE_REPORT_INTERVAL_S, SERVICE_ROTATE_MB,
};
pub use safety_config::{
    DeadlineConfig, HandleConfig, LimitsConfig, RetiredKey, DEFAULT_MAX_LATE_S,
    DEFAULT_SENSOR_STALE_S, MAX_DEADLINE_WINDOW_RELEASES, MAX_WATCH_TIME_S,
};
pub use schema::{
    ControllerConfig, PlantConfig, PlantModel, RtSection, SafetyConfig, Scenario, TimingConfig,
    TrajectoryConfig, TriggerMode, VelocityEstimatorConfig, WakeMode, DEFAULT_COMMAND_TIMEOUT_S,
    MAX_SPIN_US,
};
/// The TOML crate the `[law]` table is written in (`Scenario::law` is a `toml::Table`).
pub use toml;
pub use trajectory_config::{MatsuokaConfig, SureshCircleConfig, XyStepsConfig, MAX_STEP_TARGETS};
pub use worm_table::{validate_worm_table, WormJointTable};
