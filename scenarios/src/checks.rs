//! The value checks every part of a scenario uses, so that every message has the same shape:
//! `FILE: FIELD = VALUE: what is allowed`. Public so that the laws, which validate their own
//! tables in the controller crate, write their messages the same way.

use crate::error::ScenarioError;

/// The error for `field` = `value` in `file`, saying what is `allowed`.
pub fn invalid(file: &str, field: &str, value: impl ToString, allowed: &str) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.to_string(),
        field: field.to_string(),
        value: value.to_string(),
        allowed: allowed.to_string(),
    }
}

/// `v` must be finite and > 0 (`unit` names the unit in the message).
pub fn positive(file: &str, field: &str, v: f64, unit: &str) -> Result<(), ScenarioError> {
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
pub fn non_negative(file: &str, field: &str, v: f64, unit: &str) -> Result<(), ScenarioError> {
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

/// Every element of `v` must be finite and >= 0 (`field[i]` names the bad one).
pub fn all_non_negative(
    file: &str,
    field: &str,
    v: &[f64],
    unit: &str,
) -> Result<(), ScenarioError> {
    for (i, x) in v.iter().enumerate() {
        non_negative(file, &format!("{field}[{i}]"), *x, unit)?;
    }
    Ok(())
}

/// Every element of `v` must be finite and > 0 (`field[i]` names the bad one).
pub fn all_positive(file: &str, field: &str, v: &[f64], unit: &str) -> Result<(), ScenarioError> {
    for (i, x) in v.iter().enumerate() {
        positive(file, &format!("{field}[{i}]"), *x, unit)?;
    }
    Ok(())
}

/// Every element of `v` must be finite.
pub fn all_finite(file: &str, field: &str, v: &[f64], unit: &str) -> Result<(), ScenarioError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(invalid(
            file,
            field,
            format!("{v:?}"),
            &format!("must be finite ({unit})"),
        ))
    }
}
