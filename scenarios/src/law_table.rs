//! The `[law]` table as the scenarios crate sees it: TOML it hands to the law unjudged, except
//! that every number is finite; the law's own type is deserialized on demand
//! ([`Scenario::law_settings`], called by the controller's law registry); and a file in the
//! shape before `[law]` (`[controller.<law>]`) gets one error naming the new key.

use crate::checks::invalid;
use crate::error::ScenarioError;
use crate::schema::Scenario;

impl Scenario {
    /// The `[law]` table as the law's settings type `T` (the controller's law registry calls
    /// this for the law `controller.law` names); a wrong or unknown key names `law`.
    pub fn law_settings<T: serde::de::DeserializeOwned>(
        &self,
        file: &str,
    ) -> Result<T, ScenarioError> {
        table_as(
            &self.law,
            &format!("[law] (the settings of law = \"{}\")", self.controller.law),
            file,
        )
    }
}

/// A raw table (a law's `[law]`, a plant's own `[plant]` keys) as its owner's settings type
/// `T`; `what` names the table in the message, which also names the wrong or unknown key.
pub(crate) fn table_as<T: serde::de::DeserializeOwned>(
    t: &toml::Table,
    what: &str,
    file: &str,
) -> Result<T, ScenarioError> {
    toml::Value::Table(t.clone())
        .try_into()
        .map_err(|e: toml::de::Error| ScenarioError::Syntax {
            file: file.to_string(),
            reason: format!("{what}: {}", crate::validate::one_line(e.message())),
        })
}

/// The keys `[controller]` has; any other table under it is a law's settings in the shape
/// before the `[law]` table.
const CONTROLLER_KEYS: [&str; 3] = ["law", "velocity", "actuator"];

/// A file in the old shape (`[controller.<law>]`) gets one error naming the new key.
pub(crate) fn refuse_old_law_tables(table: &toml::Table, file: &str) -> Result<(), ScenarioError> {
    let Some(toml::Value::Table(c)) = table.get("controller") else {
        return Ok(());
    };
    for (key, value) in c {
        if value.is_table() && !CONTROLLER_KEYS.contains(&key.as_str()) {
            return Err(invalid(
                file,
                &format!("controller.{key}"),
                "a table",
                &format!(
                    "a law's settings now live in the top-level [law] table: move the keys of [controller.{key}] to [law] (its sub-tables to [law.<name>]) and keep law = \"...\" in [controller]"
                ),
            ));
        }
    }
    Ok(())
}

/// Every number in a raw table (a law's `[law]`, a plant's own `[plant]` keys) must be finite:
/// its owner judges the values, but a NaN or an infinity is never a setting (and would not
/// compare equal to itself after a round trip).
pub(crate) fn finite_numbers(t: &toml::Table, at: &str, file: &str) -> Result<(), ScenarioError> {
    fn check(v: &toml::Value, at: &str, file: &str) -> Result<(), ScenarioError> {
        match v {
            toml::Value::Float(x) if !x.is_finite() => {
                Err(invalid(file, at, x, "must be a finite number"))
            }
            toml::Value::Array(a) => a
                .iter()
                .enumerate()
                .try_for_each(|(i, x)| check(x, &format!("{at}[{i}]"), file)),
            toml::Value::Table(t) => finite_numbers(t, at, file),
            _ => Ok(()),
        }
    }
    t.iter()
        .try_for_each(|(k, v)| check(v, &format!("{at}.{k}"), file))
}
