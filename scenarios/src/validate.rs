//! Loading a scenario: TOML → arm resolution → typed schema → value checks of the common
//! sections (timing, real-time set-up, controller interface, trajectory, plant, safety,
//! hardware backend). Every
//! error names the file, the field and what is allowed. The `[law]` table is the law's own:
//! the controller's law registry deserializes and checks it (see [`Scenario::law_settings`]).

use crate::angle_frame::AngleFrame;
use crate::builtin::{builtin_arm, builtin_scenario};
use crate::checks::invalid;
use crate::error::ScenarioError;
use crate::schema::{Scenario, TimingConfig, TrajectoryConfig, TriggerMode, WakeMode, MAX_SPIN_US};
use arm_model::ArmParams;
use arm_model::{frame_b_to_a, Vec2};
use std::path::Path;

/// toml's messages span several lines (with a source excerpt); a scenario error is one line.
pub(crate) fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

impl Scenario {
    /// Loads `path`; relative arm paths are resolved against the file's folder.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Unreadable {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::from_toml_str(&text, &file, base)
    }

    /// A scenario shipped in `scenarios/` by name (e.g. `"default"`).
    pub fn builtin(name: &str) -> Result<Scenario, ScenarioError> {
        let text = builtin_scenario(name).ok_or_else(|| ScenarioError::Unreadable {
            file: format!("builtin:{name}"),
            reason: format!(
                "no such built-in scenario; built-in scenarios are: {}",
                crate::BUILTIN_SCENARIOS
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })?;
        Self::from_toml_str(text, &format!("builtin:{name}"), Path::new("."))
    }

    /// Parses and validates scenario text. `file` is used in messages, `base` to resolve arm paths.
    pub fn from_toml_str(text: &str, file: &str, base: &Path) -> Result<Scenario, ScenarioError> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
            file: file.to_string(),
            reason: one_line(&e.to_string()),
        })?;
        let arm = match table.remove("arm") {
            None => {
                return Err(ScenarioError::Arm {
                    file: file.to_string(),
                    reason: "missing: give `arm = \"builtin:microbox\"` (microbox, suresh, reedman, xm430-two-link), a path to an arm file, or an [arm] table".to_string(),
                })
            }
            Some(v) => resolve_arm(v, file, base)?,
        };
        let arm_value = toml::Value::try_from(&arm).map_err(|e| ScenarioError::Arm {
            file: file.to_string(),
            reason: e.to_string(),
        })?;
        table.insert("arm".to_string(), arm_value);
        crate::law_table::refuse_old_law_tables(&table, file)?;
        let scenario: Scenario =
            toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| ScenarioError::Syntax {
                    file: file.to_string(),
                    reason: one_line(&e.to_string()),
                })?;
        let mut scenario = to_frame_a(scenario);
        scenario.hardware.resolve_paths(base);
        scenario.validate(file)?;
        Ok(scenario)
    }

    /// The resolved scenario as a self-contained TOML file.
    pub fn to_toml_string(&self) -> Result<String, ScenarioError> {
        toml::to_string_pretty(self).map_err(|e| ScenarioError::Syntax {
            file: self.name.clone(),
            reason: format!("cannot serialize: {e}"),
        })
    }

    /// Checks every value against what is allowed.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        if self.name.trim().is_empty() {
            return Err(invalid(file, "name", "\"\"", "must not be empty"));
        }
        ipc_types::arm_name_ok(&self.arm_name)
            .then_some(())
            .ok_or_else(|| {
                invalid(
                    file,
                    "arm_name",
                    &self.arm_name,
                    &format!("use {}", ipc_types::ARM_NAME_RULE),
                )
            })?;
        self.arm.validate(file).map_err(|e| ScenarioError::Arm {
            file: file.to_string(),
            reason: e.to_string(),
        })?;
        validate_timing(&self.timing, file)?;
        crate::controller_checks::validate_controller(&self.controller, file)?;
        crate::law_table::finite_numbers(&self.law, "law", file)?;
        if let Some(t) = &self.trajectory {
            crate::trajectory_checks::validate_trajectory(t, file)?;
        }
        let timed =
            matches!(&self.trajectory, Some(t) if !matches!(t, TrajectoryConfig::GuidedCircle(_)));
        if !timed && self.timing.duration_s.is_none() {
            return Err(invalid(
                file,
                "timing.duration_s",
                "missing",
                "without a time trajectory (none, or a guided path the user paces) the run has no length in time: give it in s",
            ));
        }
        crate::plant_checks::validate_plant(
            &self.plant,
            file,
            self.timing.period_ns() as f64 * 1e-9,
        )?;
        crate::plant_checks::validate_plant_interface(self, file)?;
        crate::law_table::finite_numbers(&self.plant.settings, "plant", file)?;
        crate::guided_path::validate_guided_path(self, file)?;
        self.hardware.validate(file)?;
        crate::hardware_checks::validate_hardware_fit(self, file)?;
        self.safety
            .validate(file, self.timing.period_ns() as f64 * 1e-9)?;
        self.output.validate(file)?;
        for (who, rt) in [
            ("rt.controller", &self.rt.controller),
            ("rt.plant", &self.rt.plant),
        ] {
            if let Some(p) = rt.fifo_priority {
                if !(1..=99).contains(&p) {
                    return Err(invalid(
                        file,
                        &format!("{who}.fifo_priority"),
                        p,
                        "must be 1..=99",
                    ));
                }
            }
            if let Some(cpus) = &rt.housekeeping_cpus {
                let mut sorted = cpus.clone();
                sorted.sort_unstable();
                sorted.dedup();
                if cpus.is_empty()
                    || sorted.len() != cpus.len()
                    || cpus.iter().any(|&c| c > armloop_rt::MAX_HOUSEKEEPING_CPU)
                {
                    return Err(invalid(
                        file,
                        &format!("{who}.housekeeping_cpus"),
                        format!("{cpus:?}"),
                        &format!(
                            "a non-empty list of distinct CPU numbers 0..={} (or no key: the CPUs no loop is pinned to)",
                            armloop_rt::MAX_HOUSEKEEPING_CPU
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

fn resolve_arm(v: toml::Value, file: &str, base: &Path) -> Result<ArmParams, ScenarioError> {
    let arm_err = |reason: String| ScenarioError::Arm {
        file: file.to_string(),
        reason: one_line(&reason),
    };
    match v {
        toml::Value::String(s) => {
            if let Some(name) = s.strip_prefix("builtin:") {
                let text = builtin_arm(name).ok_or_else(|| {
                    arm_err(format!(
                        "`{s}` is not a built-in arm; use one of: {}",
                        crate::BUILTIN_ARMS
                            .iter()
                            .map(|(n, _)| format!("builtin:{n}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                })?;
                ArmParams::from_toml_str(text, &format!("builtin:{name}"))
                    .map_err(|e| arm_err(e.to_string()))
            } else {
                let path = base.join(&s);
                ArmParams::load(&path).map_err(|e| arm_err(e.to_string()))
            }
        }
        toml::Value::Table(t) => {
            let text = toml::to_string(&t).map_err(|e| arm_err(e.to_string()))?;
            ArmParams::from_toml_str(&text, &format!("{file} [arm]"))
                .map_err(|e| arm_err(e.to_string()))
        }
        other => Err(arm_err(format!(
            "must be \"builtin:<name>\", a path to an arm file, or an [arm] table, not a {}",
            other.type_str()
        ))),
    }
}

fn validate_timing(t: &TimingConfig, file: &str) -> Result<(), ScenarioError> {
    if !(100..=10_000).contains(&t.period_us) {
        return Err(invalid(
            file,
            "timing.period_us",
            t.period_us,
            "must be 100..=10000 µs (10 kHz to 100 Hz)",
        ));
    }
    if let Some(d) = t.duration_s {
        if !(d.is_finite() && d > 0.0 && d <= 86_400.0) {
            return Err(invalid(
                file,
                "timing.duration_s",
                d,
                "must be > 0 and at most 86400 s",
            ));
        }
    }
    if let Some(b) = t.deadline_budget_us {
        if b == 0 || b > t.period_us {
            return Err(invalid(
                file,
                "timing.deadline_budget_us",
                b,
                "must be 1..=period_us",
            ));
        }
    }
    if !(t.start_timeout_s.is_finite() && t.start_timeout_s > 0.0 && t.start_timeout_s <= 600.0) {
        return Err(invalid(
            file,
            "timing.start_timeout_s",
            t.start_timeout_s,
            "must be > 0 and at most 600 s",
        ));
    }
    if !(t.controller_phase.is_finite() && (0.0..1.0).contains(&t.controller_phase)) {
        return Err(invalid(
            file,
            "timing.controller_phase",
            t.controller_phase,
            "must be in [0, 1)",
        ));
    }
    // Half the period at most: the spin's share of the core stays at or below 50 %, leaving
    // the cycle, the other threads and RT throttling (sched_rt_runtime_us) their room. Checked
    // with `wake = "sleep"` too, so that a mistyped margin is refused before it is switched on.
    if t.spin_us == 0 || t.spin_us > MAX_SPIN_US || 2 * t.spin_us > t.period_us {
        return Err(invalid(
            file,
            "timing.spin_us",
            t.spin_us,
            &format!(
                "must be 1..={MAX_SPIN_US} µs and at most half of period_us ({})",
                t.period_us
            ),
        ));
    }
    if t.wake == WakeMode::SleepSpin && t.trigger == TriggerMode::Sensor {
        return Err(invalid(
            file,
            "timing.wake",
            "\"sleep_spin\"",
            "needs trigger = \"timer\": in sensor mode each sensor frame wakes the loop, there is no release time to spin to",
        ));
    }
    Ok(())
}

/// Converts every angle written in frame B to frame A (SEEDS-SPEC §0.1), once, at load.
fn to_frame_a(mut s: Scenario) -> Scenario {
    if s.plant.initial_q_frame == AngleFrame::B {
        let q = frame_b_to_a(Vec2::new(s.plant.initial_q[0], s.plant.initial_q[1]));
        s.plant.initial_q = [q[0], q[1]];
        s.plant.initial_q_frame = AngleFrame::A;
    }
    if let Some(TrajectoryConfig::Matsuoka(m)) = &mut s.trajectory {
        if m.center_frame == AngleFrame::B {
            let q = frame_b_to_a(Vec2::new(m.center[0], m.center[1]));
            m.center = [q[0], q[1]];
            m.center_frame = AngleFrame::A;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_scenario_loads_and_round_trips() {
        let s = Scenario::builtin("default").unwrap();
        let text = s.to_toml_string().unwrap();
        let back = Scenario::from_toml_str(&text, "resolved.toml", Path::new(".")).unwrap();
        assert_eq!(s, back);
    }

    fn with(replace: &str, by: &str) -> Result<Scenario, ScenarioError> {
        edited(&[(replace, by)])
    }

    #[test]
    fn a_zero_period_names_the_file_and_field() {
        let e = with("period_us = 1000", "period_us = 0")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.toml") && e.contains("timing.period_us"),
            "{e}"
        );
    }

    /// The default scenario with each `(from, to)` replaced once.
    fn edited(edits: &[(&str, &str)]) -> Result<Scenario, ScenarioError> {
        let mut text = crate::builtin_scenario("default").unwrap().to_string();
        for (from, to) in edits {
            assert!(text.contains(from), "default.toml has no `{from}`");
            text = text.replacen(from, to, 1);
        }
        Scenario::from_toml_str(&text, "bad.toml", Path::new("."))
    }

    #[test]
    fn housekeeping_cpus_default_to_the_cpus_no_loop_uses() {
        let s = Scenario::builtin("default").unwrap();
        // Controller loop on CPU 1, plant on 0 (scenarios/default.toml).
        let on = |allowed: &[usize]| s.rt.default_housekeeping_cpus(allowed);
        assert_eq!(on(&[0, 1, 2, 3]), Some(vec![2, 3]));
        // A 2-CPU host: everything but the controller's CPU.
        assert_eq!(on(&[0, 1]), Some(vec![0]));
        // Nothing but the controller's CPU: leave the helpers where they are.
        assert_eq!(on(&[1]), None);
        assert_eq!(on(&[]), None);
        let ctl = s.rt.controller_request(&[0, 1, 2]);
        assert_eq!(ctl.housekeeping_cpus, Some(vec![2]));
        assert_eq!(
            s.rt.plant_request(&[0, 1, 2]).housekeeping_cpus,
            Some(vec![2])
        );
        // A scenario's own set wins.
        let own = with("[rt.plant]\n", "[rt.plant]\nhousekeeping_cpus = [1, 3]\n").unwrap();
        assert_eq!(
            own.rt.plant_request(&[0, 1, 2]).housekeeping_cpus,
            Some(vec![1, 3])
        );
    }

    #[test]
    fn bad_housekeeping_cpus_are_refused_with_the_field() {
        for bad in ["[]", "[0, 0]", "[256]"] {
            let e = with(
                "[rt.controller]\n",
                &format!("[rt.controller]\nhousekeeping_cpus = {bad}\n"),
            )
            .unwrap_err()
            .to_string();
            assert!(e.contains("rt.controller.housekeeping_cpus"), "{bad}: {e}");
        }
    }

    #[test]
    fn sleep_spin_is_read_and_its_margin_bounded() {
        const SPIN: (&str, &str) = ("wake = \"sleep\"", "wake = \"sleep_spin\"");
        let s = edited(&[SPIN]).unwrap();
        assert_eq!(s.timing.wake, WakeMode::SleepSpin);
        assert_eq!(s.timing.spin_ns(), 50_000);
        assert_eq!(Scenario::builtin("default").unwrap().timing.spin_ns(), 0);
        for bad in ["spin_us = 0", "spin_us = 101"] {
            let e = edited(&[SPIN, ("spin_us = 50", bad)])
                .unwrap_err()
                .to_string();
            assert!(e.contains("timing.spin_us") && e.contains("1..=100"), "{e}");
        }
        let e = edited(&[
            SPIN,
            ("period_us = 1000", "period_us = 100"),
            ("deadline_budget_us = 500", "deadline_budget_us = 50"),
            ("spin_us = 50", "spin_us = 60"),
        ])
        .unwrap_err()
        .to_string();
        assert!(e.contains("half of period_us (100)"), "{e}");
        let e = edited(&[SPIN, ("trigger = \"timer\"", "trigger = \"sensor\"")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("timing.wake") && e.contains("trigger"), "{e}");
        let e = edited(&[("wake = \"sleep\"", "wake = \"spin\"")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("sleep_spin"), "{e}");
    }

    #[test]
    fn an_unknown_key_is_refused() {
        let e = with("[timing]", "[timing]\nperiod_ms = 1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.toml") && e.contains("period_ms"), "{e}");
    }

    #[test]
    fn an_unknown_builtin_arm_lists_the_known_ones() {
        let e = with("arm = \"builtin:microbox\"", "arm = \"builtin:nope\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("builtin:microbox") && e.contains("arm"), "{e}");
    }

    #[test]
    fn a_missing_arm_file_names_the_path() {
        let e = with("arm = \"builtin:microbox\"", "arm = \"no/such/arm.toml\"")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.toml") && e.contains("no/such/arm.toml"),
            "{e}"
        );
    }

    #[test]
    fn a_law_table_in_the_old_shape_gets_one_error_naming_the_new_key() {
        let e = with("[law]", "[controller.method1]")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.toml")
                && e.contains("controller.method1")
                && e.contains("top-level [law] table"),
            "{e}"
        );
    }

    #[test]
    fn a_law_table_with_a_nan_is_refused_by_path() {
        let e = with("kp = 6000.0", "kp = nan").unwrap_err().to_string();
        assert!(e.contains("law.kp") && e.contains("finite"), "{e}");
    }

    #[test]
    fn the_law_table_reaches_the_law_as_written() {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Gains {
            #[allow(dead_code)]
            kp: f64,
        }
        let s = Scenario::builtin("default").unwrap();
        assert_eq!(s.controller.law, "method1");
        let e = s.law_settings::<Gains>("x.toml");
        assert!(
            e.is_err(),
            "unknown keys (kd, elbow) are the law's to refuse"
        );
        let text = with("kp = 6000.0", "kp = -1.0").unwrap().law["kp"].clone();
        assert_eq!(
            text.as_float(),
            Some(-1.0),
            "the scenario crate does not judge law values"
        );
    }

    #[test]
    fn an_inline_arm_with_a_negative_mass_names_the_link() {
        let s = Scenario::builtin("default").unwrap();
        let text = s
            .to_toml_string()
            .unwrap()
            .replacen("mass = 0.1", "mass = -0.1", 1);
        let e = Scenario::from_toml_str(&text, "inline.toml", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.contains("inline.toml") && e.contains("mass"), "{e}");
    }
}
