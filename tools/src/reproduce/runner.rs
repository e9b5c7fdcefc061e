//! Runs one shipped scenario for the reproduction, offline (lockstep, `armloop simulate`) or
//! through the real daemons (`--hil`, `armloop run`), into its own folder, and reads back its
//! telemetry. HIL runs use the arm name `repro`, never the default `arm0`.

use super::rows::{self, Row};
use crate::error::ToolError;
use crate::launcher::{self, RunRequest};
use scenarios::Scenario;
use std::path::Path;

/// The arm name of reproduction runs through the daemons.
pub const HIL_ARM_NAME: &str = "repro";

/// HIL runs of one scenario tried before giving up.
pub const HIL_ATTEMPTS: u32 = 3;

/// Runs the built-in scenario `name` into `dir` and returns its telemetry.
pub fn run(name: &str, dir: &Path, hil: bool) -> Result<(Scenario, Vec<Row>), ToolError> {
    let mut scenario = Scenario::builtin(name)?;
    std::fs::create_dir_all(dir).map_err(|e| ToolError::File {
        file: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    if hil {
        scenario.arm_name = HIL_ARM_NAME.to_string();
        let input = dir.join("scenario-input.toml");
        std::fs::write(&input, scenario.to_toml_string()?).map_err(|e| ToolError::File {
            file: input.display().to_string(),
            reason: e.to_string(),
        })?;
        // A run cut short by a latched fault (e.g. the deadline watchdog after a host stall,
        // MACHINE-NOTES.md) measures nothing about tracking: try again, at most three times.
        let mut failure = None;
        for attempt in 1..=HIL_ATTEMPTS {
            let outcome = launcher::run(&RunRequest {
                scenario: Some(input.clone()),
                duration_s: None,
                out: Some(dir.to_path_buf()),
            })?;
            match outcome.failure {
                None => {
                    failure = None;
                    break;
                }
                Some(f) => {
                    eprintln!(
                        "armloop: {name}: HIL attempt {attempt} of {HIL_ATTEMPTS} failed: {f}"
                    );
                    failure = Some(f);
                }
            }
        }
        if let Some(f) = failure {
            return Err(ToolError::RunFailed(format!("{name}: {f}")));
        }
    } else {
        crate::run_dir::write(dir, "scenario.toml", &scenario.to_toml_string()?)?;
        crate::simulate::simulate_into(&scenario, &format!("builtin:{name}"), dir)?;
    }
    let rows = rows::read(dir)?;
    Ok((scenario, rows))
}
