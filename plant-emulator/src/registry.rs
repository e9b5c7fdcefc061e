//! The plant registry: the one place that names the plant models. `[plant] model` →
//! constructor and validator ([`PLANTS`], one line per model); [`validate`] deserializes and
//! checks the model's own `[plant]` keys (the plant binary, `armloop run` and `armloop
//! simulate` call it before anything starts); [`build`] makes the scenario's plant as a boxed
//! [`EmulatedPlant`] for the plant binary, `armloop simulate`, the benchmarks and the
//! conformance suite. A plant's code and config live in its own module (`rigid_plant`,
//! `dual_worm`).

use crate::dual_worm::{DriveKind, DualWormEmulator};
use crate::error::PlantBuildError;
use crate::plant::EmulatedPlant;
use crate::rigid_plant;
use scenarios::{PlantModel, Scenario, ScenarioError};

/// Builds a plant from the scenario (its `[plant]` tables, arm, timing and trajectory), at its
/// initial state, braked.
pub type Constructor = fn(&Scenario) -> Result<Box<dyn EmulatedPlant>, PlantBuildError>;

/// Deserializes the model's own `[plant]` keys and checks them against the whole scenario
/// (file `file`); every message names the file and the field.
pub type Validator = fn(&Scenario, &str) -> Result<(), ScenarioError>;

/// Every plant a scenario can name: (`[plant] model`, constructor, validator).
pub const PLANTS: &[(PlantModel, Constructor, Validator)] = &[
    (
        PlantModel::RigidArm,
        rigid_plant::rigid_arm,
        rigid_plant::validate,
    ),
    (
        PlantModel::MicroboxRig,
        rigid_plant::microbox_rig,
        rigid_plant::validate,
    ),
    (
        PlantModel::DualWormArm,
        worm_rig_boxed,
        crate::dual_worm::validate,
    ),
    (
        PlantModel::SingleWormArm,
        worm_rig_boxed,
        crate::dual_worm::validate,
    ),
];

fn entry(model: PlantModel) -> Option<&'static (PlantModel, Constructor, Validator)> {
    PLANTS.iter().find(|(m, _, _)| *m == model)
}

/// Checks the plant scenario `s` (loaded from `file`) names: its model's own keys
/// deserialize, and their values are allowed. A bad plant table starts nothing: every entry
/// point calls this before it starts a process or a thread.
pub fn validate(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    match entry(s.plant.model) {
        Some((_, _, check)) => check(s, file),
        None => Err(scenarios::checks::invalid(
            file,
            "plant.model",
            s.plant.model.as_str(),
            "has no line in the plant registry",
        )),
    }
}

/// The plant scenario `s` names, at its initial state. [`validate`] reports a bad or missing
/// table first, with the file; a missing one is still an error here, never a panic.
pub fn build(s: &Scenario) -> Result<Box<dyn EmulatedPlant>, PlantBuildError> {
    let (_, make, _) = entry(s.plant.model).ok_or(PlantBuildError::Unregistered(s.plant.model))?;
    make(s)
}

/// The model's own `[plant]` keys as its config type `T`, for a constructor.
pub(crate) fn settings<T: serde::de::DeserializeOwned>(s: &Scenario) -> Result<T, PlantBuildError> {
    s.plant_settings(&s.name)
        .map_err(|e| PlantBuildError::Settings(e.to_string()))
}

/// 000's rig as its own type, for the paper runs that read its truth beyond
/// [`EmulatedPlant`] (handle, per-joint drive motion): the drive the scenario's model names.
pub fn worm_rig(s: &Scenario) -> Result<DualWormEmulator, PlantBuildError> {
    let kind = match s.plant.model {
        PlantModel::DualWormArm => DriveKind::DualWorm,
        PlantModel::SingleWormArm => DriveKind::SingleWorm,
        other => return Err(PlantBuildError::NotWormDriven(other)),
    };
    DualWormEmulator::from_scenario(s, kind)
}

fn worm_rig_boxed(s: &Scenario) -> Result<Box<dyn EmulatedPlant>, PlantBuildError> {
    Ok(Box::new(worm_rig(s)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn builtin(name: &str) -> Scenario {
        Scenario::builtin(name).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    #[test]
    fn every_model_has_exactly_one_line() {
        for m in [
            PlantModel::RigidArm,
            PlantModel::MicroboxRig,
            PlantModel::DualWormArm,
            PlantModel::SingleWormArm,
        ] {
            assert_eq!(
                PLANTS.iter().filter(|(n, _, _)| *n == m).count(),
                1,
                "{m:?}"
            );
        }
    }

    #[test]
    fn the_plant_built_is_the_model_named() {
        for name in [
            scenarios::DEFAULT_SCENARIO,
            "microbox-method1",
            "reedman-pointer",
            "reedman-single-worm",
        ] {
            let s = builtin(name);
            let plant = build(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(plant.model(), s.plant.model, "{name}");
            assert_eq!(plant.periods_integrated(), 0, "{name}");
        }
    }

    /// The error building scenario `name` gives once `spoil` removed a section from it.
    fn refusal(name: &str, spoil: impl FnOnce(&mut Scenario)) -> Option<PlantBuildError> {
        let mut s = builtin(name);
        spoil(&mut s);
        build(&s).err()
    }

    #[test]
    fn a_missing_plant_section_is_a_typed_error_not_a_panic() {
        let missing = |model, section| Some(PlantBuildError::MissingSection { model, section });
        assert_eq!(
            refusal("microbox-method1", |s| {
                s.plant.settings.remove("motors");
            }),
            missing(PlantModel::MicroboxRig, "plant.motors")
        );
        assert_eq!(
            refusal("reedman-pointer", |s| {
                s.plant.settings.remove("operator");
            }),
            missing(PlantModel::DualWormArm, "plant.operator")
        );
        assert_eq!(
            refusal("reedman-pointer", |s| {
                s.plant.settings.remove("dual_worm");
            }),
            missing(PlantModel::DualWormArm, "plant.dual_worm")
        );
        assert_eq!(
            refusal("reedman-single-worm", |s| s.trajectory = None),
            Some(PlantBuildError::MissingPath(PlantModel::SingleWormArm))
        );
    }

    #[test]
    fn only_a_worm_driven_scenario_gives_a_worm_rig() {
        let s = builtin(scenarios::DEFAULT_SCENARIO);
        assert_eq!(
            worm_rig(&s).err(),
            Some(PlantBuildError::NotWormDriven(PlantModel::RigidArm))
        );
    }
}
