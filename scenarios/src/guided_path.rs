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

/// The guided circle, wherever it is used, is checked against the arm's reach (the worm-driven
/// rig's own checks, that its operator has the circle and the arm starts on it, are the plant
/// emulator's).
pub(crate) fn validate_guided_path(
    s: &crate::schema::Scenario,
    file: &str,
) -> Result<(), ScenarioError> {
    if let Some(crate::schema::TrajectoryConfig::GuidedCircle(c)) = &s.trajectory {
        validate_guided_circle(c, file)?;
        let links = &s.arm.link;
        if let (Some(l1), Some(l2)) = (links.first(), links.get(1)) {
            validate_guided_circle_reach(c, l1.length, l2.length, file)?;
        }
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
    fn a_guided_path_needs_a_run_length_and_must_be_reachable() {
        let e = err("duration_s = 60.0", "# no duration");
        assert!(e.contains("timing.duration_s"), "{e}");
        let e = err("center = [0.60, 0.15]", "center = [0.85, 0.15]");
        assert!(
            e.contains("trajectory.center") && e.contains("reaches"),
            "{e}"
        );
    }
}
