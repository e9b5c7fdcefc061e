//! The one error type of scenario loading: every message names the file, the field and what is allowed.

use thiserror::Error;

/// Why a scenario could not be loaded.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Unreadable { file: String, reason: String },
    /// TOML syntax error, unknown key, missing key or wrong type (toml's message names the key and line).
    #[error("{file}: {reason}")]
    Syntax { file: String, reason: String },
    /// A value is outside what is allowed.
    #[error("{file}: {field} = {value}: {allowed}")]
    Invalid {
        file: String,
        field: String,
        value: String,
        allowed: String,
    },
    /// The arm the scenario names is invalid or missing.
    #[error("{file}: arm: {reason}")]
    Arm { file: String, reason: String },
}
