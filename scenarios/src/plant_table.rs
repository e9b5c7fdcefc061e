//! The plant's own keys as the scenarios crate sees them: TOML it hands to the plant emulator's
//! registry unjudged, except that every number is finite; the model's own type is
//! deserialized on demand ([`Scenario::plant_settings`]) and written back through one helper
//! ([`PlantConfig::set_settings`], for tools that edit a plant's config).

use crate::error::ScenarioError;
use crate::schema::{PlantConfig, Scenario};

impl Scenario {
    /// The `[plant]` keys beyond the common ones as the model's config type `T` (the plant
    /// emulator's registry calls this for the model `plant.model` names); a wrong or unknown
    /// key is named in the message.
    pub fn plant_settings<T: serde::de::DeserializeOwned>(
        &self,
        file: &str,
    ) -> Result<T, ScenarioError> {
        crate::law_table::table_as(
            &self.plant.settings,
            &format!(
                "[plant] (the settings of model = \"{}\")",
                self.plant.model.as_str()
            ),
            file,
        )
    }
}

impl PlantConfig {
    /// Replaces the model's own keys by `settings` serialized (the inverse of
    /// [`Scenario::plant_settings`]).
    pub fn set_settings<T: serde::Serialize>(&mut self, settings: &T) -> Result<(), ScenarioError> {
        match toml::Value::try_from(settings) {
            Ok(toml::Value::Table(t)) => {
                self.settings = t;
                Ok(())
            }
            Ok(_) => Err(ScenarioError::Syntax {
                file: "[plant]".to_string(),
                reason: "a plant's settings must serialize to a table".to_string(),
            }),
            Err(e) => Err(ScenarioError::Syntax {
                file: "[plant]".to_string(),
                reason: format!("cannot serialize the plant's settings: {e}"),
            }),
        }
    }
}
