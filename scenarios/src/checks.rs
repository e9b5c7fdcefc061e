//! The value checks every part of a scenario uses, so that every message has the same shape:
//! `FILE: FIELD = VALUE: what is allowed`.

use crate::error::ScenarioError;

/// The error for `field` = `value` in `file`, saying what is `allowed`.
pub(crate) fn invalid(
    file: &str,
    field: &str,
    value: impl ToString,
    allowed: &str,
) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.to_string(),
        field: field.to_string(),
        value: value.to_string(),
        allowed: allowed.to_string(),
    }
}

/// `v` must be finite and > 0 (`unit` names the unit in the message).
pub(crate) fn positive(file: &str, field: &str, v: f64, unit: &str) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            file,
            field,
            v,
            &format!("must be a finite number > 0 {unit}"),
        ))
    }
}

/// `v` must be finite and >= 0.
pub(crate) fn non_negative(
    file: &str,
    field: &str,
    v: f64,
    unit: &str,
) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            file,
            field,
            v,
            &format!("must be a finite number >= 0 {unit}"),
        ))
    }
}
