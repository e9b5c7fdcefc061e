//! Runs one shipped scenario for the reproduction, offline (lockstep, `armloop simulate`) or
//! through the real daemons (`--hil`, `armloop run`), into its own folder, and reads back its
//! telemetry. HIL runs use the arm name `repro`, never the default `arm0`. A HIL run that
//! failed is tried again (at most [`HIL_ATTEMPTS`] times), and every attempt, why it failed
//! included, is recorded for `reproduction.json` ([`take_attempts`]; finding 16).

use super::rows::{self, Row};
use crate::error::ToolError;
use crate::launcher::{self, RunRequest};
use scenarios::Scenario;
use std::path::Path;
use std::sync::Mutex;

/// One HIL attempt of one run, as `reproduction.json` lists it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct HilAttempt {
    /// The scenario (or experiment) name.
    pub run: String,
    /// 1-based attempt number.
    pub attempt: u32,
    /// Why it was not used (None: it completed and is the one measured).
    pub failure: Option<String>,
}

/// Every HIL attempt since the last [`take_attempts`] (the reproduction runs one experiment
/// after another on one thread; the lock is never contended).
static ATTEMPTS: Mutex<Vec<HilAttempt>> = Mutex::new(Vec::new());

/// The HIL attempts recorded so far, in order; clears the record.
pub fn take_attempts() -> Vec<HilAttempt> {
    std::mem::take(&mut *ATTEMPTS.lock().unwrap_or_else(|e| e.into_inner()))
}

/// Runs `input` through the daemons into `dir`, trying again after a failed run at most
/// [`HIL_ATTEMPTS`] times; records every attempt under `name`; the last failure if none
/// completed.
pub fn run_hil(name: &str, input: &Path, dir: &Path) -> Result<(), ToolError> {
    let mut failure = None;
    for attempt in 1..=HIL_ATTEMPTS {
        let outcome = launcher::run(&RunRequest {
            scenario: Some(input.to_path_buf()),
            duration_s: None,
            out: Some(dir.to_path_buf()),
        })?;
        failure = outcome.failure;
        ATTEMPTS
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(HilAttempt {
                run: name.to_string(),
                attempt,
                failure: failure.clone(),
            });
        match &failure {
            None => break,
            Some(f) => {
                eprintln!("armloop: {name}: HIL attempt {attempt} of {HIL_ATTEMPTS} failed: {f}")
            }
        }
    }
    match failure {
        None => Ok(()),
        Some(f) => Err(ToolError::RunFailed(format!("{name}: {f}"))),
    }
}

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
        // MACHINE-NOTES.md) measures nothing about tracking: try again, recorded.
        run_hil(name, &input, dir)?;
    } else {
        crate::run_dir::write(dir, "scenario.toml", &scenario.to_toml_string()?)?;
        crate::simulate::simulate_into(&scenario, &format!("builtin:{name}"), dir)?;
    }
    let rows = rows::read(dir)?;
    Ok((scenario, rows))
}
