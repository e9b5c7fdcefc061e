//! 000's predefined path (`[trajectory] kind = "guided_circle"`, 000 §1.2 (c)), read by the
//! guided law and by the virtual operator, its validation, and the checks that a worm-driven
//! rig comes with its path, its tables and a run length.

use crate::checks::{invalid, positive};
use crate::error::ScenarioError;
use serde::{Deserialize, Serialize};

/// `[trajectory] kind = "guided_circle"` (000 §1.2 (c)): the predefined path P(s), a circle
/// whose arc-length parameter s is advanced by the user's force, not by time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuidedCircleConfig {
    /// Centre (m).
    pub center: [f64; 2],
    /// Radius (m); the paper's 50 mm diameter is 0.025.
    pub radius: f64,
    /// Polar angle of the start point about the centre (rad, from +x, CCW).
    pub start_angle: f64,
    /// Sense of travel: counter-clockwise if true.
    pub counter_clockwise: bool,
}

/// Checks `[trajectory] kind = "guided_circle"`.
pub fn validate_guided_circle(c: &GuidedCircleConfig, file: &str) -> Result<(), ScenarioError> {
    if !c.center.iter().all(|v| v.is_finite()) {
        return Err(invalid(
            file,
            "trajectory.center",
            format!("{:?}", c.center),
            "must be finite (m)",
        ));
    }
    positive(file, "trajectory.radius", c.radius, "m")?;
    if !c.start_angle.is_finite() {
        return Err(invalid(
            file,
            "trajectory.start_angle",
            c.start_angle,
            "must be finite (rad)",
        ));
    }
    Ok(())
}

/// Checks that the whole circle lies inside the arm's reach annulus |l1 - l2| <= r <= l1 + l2
/// (SEEDS-SPEC §0.3), with a margin away from the singular boundary.
pub fn validate_guided_circle_reach(
    c: &GuidedCircleConfig,
    l1: f64,
    l2: f64,
    file: &str,
) -> Result<(), ScenarioError> {
    let d = c.center[0].hypot(c.center[1]);
    let (r_min, r_max) = ((l1 - l2).abs(), l1 + l2);
    let margin = 1e-3;
    if d - c.radius < r_min + margin || d + c.radius > r_max - margin {
        return Err(invalid(
            file,
            "trajectory.center",
            format!("{:?} (radius {})", c.center, c.radius),
            &format!(
                "the circle spans r = {:.4}..{:.4} m from the base; the arm reaches {r_min:.4}..{r_max:.4} m (keep 1 mm inside)",
                d - c.radius,
                d + c.radius
            ),
        ));
    }
    Ok(())
}

/// The checks of a worm-driven rig (000): its operator follows the predefined path, so it
/// needs the guided circle, the arm must start on it, and the rig needs its tables. Which law
/// may drive it (one that commands worm motor torques) is the controller's law registry's check.
pub(crate) fn validate_worm_rig(
    s: &crate::schema::Scenario,
    file: &str,
) -> Result<(), ScenarioError> {
    use crate::schema::TrajectoryConfig;
    let circle = match &s.trajectory {
        Some(TrajectoryConfig::GuidedCircle(c)) => Some(c),
        _ => None,
    };
    if let Some(c) = circle {
        validate_guided_circle(c, file)?;
        let links = &s.arm.link;
        if let (Some(l1), Some(l2)) = (links.first(), links.get(1)) {
            validate_guided_circle_reach(c, l1.length, l2.length, file)?;
        }
    }
    if !s.plant.model.worm_driven() {
        return Ok(());
    }
    let Some(circle) = circle else {
        return Err(invalid(
            file,
            "trajectory.kind",
            "not guided_circle",
            "the worm-driven plants' operator follows a predefined path: use kind = \"guided_circle\"",
        ));
    };
    let p = s.plant.dual_worm.as_ref().ok_or_else(|| {
        invalid(file, "plant.dual_worm", "missing", "the worm-driven plants need a [plant.dual_worm] table (joint, backlash, contact, compliance, motor, sensors)")
    })?;
    crate::worm_plant::validate_dual_worm_plant(p, file)?;
    let o = s.plant.operator.as_ref().ok_or_else(|| {
        invalid(file, "plant.operator", "missing", "the worm-driven plants need a [plant.operator] table: the virtual person at the handle")
    })?;
    crate::operator_config::validate_operator(o, file)?;
    // The arm must start on the path (the guided law starts at the nearest path point).
    let arm = arm_model::Arm::new(&s.arm);
    let tip = arm.forward(arm_model::Vec2::new(
        s.plant.initial_q[0],
        s.plant.initial_q[1],
    ));
    let off =
        (tip - arm_model::Vec2::new(circle.center[0], circle.center[1])).norm() - circle.radius;
    if off.abs() > 1e-3 {
        return Err(invalid(
            file,
            "plant.initial_q",
            format!("{:?}", s.plant.initial_q),
            &format!(
                "puts the tip {:.2} mm off the guided circle; start within 1 mm of it",
                off.abs() * 1e3
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::{Scenario, ScenarioError};
    use std::path::Path;

    fn with(replace: &str, by: &str) -> Result<Scenario, ScenarioError> {
        let text = crate::builtin_scenario("reedman-pointer").unwrap();
        assert!(
            text.contains(replace),
            "reedman-pointer.toml has no `{replace}`"
        );
        Scenario::from_toml_str(&text.replacen(replace, by, 1), "bad.toml", Path::new("."))
    }

    fn err(replace: &str, by: &str) -> String {
        with(replace, by).unwrap_err().to_string()
    }

    #[test]
    fn the_shipped_paper_000_scenarios_load_and_round_trip() {
        for name in ["reedman-pointer", "reedman-tangent", "reedman-single-worm"] {
            let s = Scenario::builtin(name).unwrap();
            let back = Scenario::from_toml_str(
                &s.to_toml_string().unwrap(),
                "resolved.toml",
                Path::new("."),
            )
            .unwrap();
            assert_eq!(s, back, "{name}");
        }
    }

    #[test]
    fn a_worm_that_would_not_self_lock_is_refused_by_name() {
        let e = err(
            "mu_dynamic = [0.10, 0.14]\nepsilon = 0.001\nlead_angle = 0.05236\n\n[plant.dual_worm.motor]",
            "mu_dynamic = [0.05, 0.14]\nepsilon = 0.001\nlead_angle = 0.05236\n\n[plant.dual_worm.motor]",
        );
        assert!(
            e.contains("bad.toml")
                && e.contains("plant.dual_worm.joint.mu_dynamic[0]")
                && e.contains("self-lock"),
            "{e}"
        );
    }

    #[test]
    fn the_plant_and_path_must_belong_together() {
        let e = err(
            "kind = \"guided_circle\"",
            "kind = \"suresh_circle\"\nomega_rad_s = 1.0",
        );
        assert!(e.contains("trajectory"), "{e}");
        let e = err("duration_s = 60.0", "# no duration");
        assert!(e.contains("timing.duration_s"), "{e}");
        let e = err(
            "initial_q = [-0.4474627493818575, 1.4657681874647324]",
            "initial_q = [-0.40, 1.4657681874647324]",
        );
        assert!(
            e.contains("plant.initial_q") && e.contains("off the guided circle"),
            "{e}"
        );
        let e = err("center = [0.60, 0.15]", "center = [0.85, 0.15]");
        assert!(
            e.contains("trajectory.center") && e.contains("reaches"),
            "{e}"
        );
    }

    #[test]
    fn the_operator_script_is_checked() {
        let e = err("push = \"pointer\"", "push = \"fixed\"");
        assert!(e.contains("plant.operator.fixed_direction"), "{e}");
        let e = err("releases = [[20.0, 22.0]]", "releases = [[20.0, 19.0]]");
        assert!(e.contains("plant.operator.releases[0]"), "{e}");
        let e = err(
            "force_profile = [[0.0, 0.0], [0.5, 0.0]",
            "force_profile = [[0.0, 0.0], [0.0, 0.0]",
        );
        assert!(e.contains("plant.operator.force_profile[1][0]"), "{e}");
        let e = err("substep_hz = 50000.0", "substep_hz = 10.0");
        assert!(e.contains("plant.dual_worm.substep_hz"), "{e}");
    }
}
