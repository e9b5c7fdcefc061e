//! Validation of `[trajectory]`: the Micro-Box ellipse and XY steps (002), the Suresh circle
//! and the Matsuoka oscillator (001). 000's guided circle is checked with its rig
//! (`guided_path`).

use crate::checks::{all_finite, invalid, non_negative, positive};
use crate::error::ScenarioError;
use crate::schema::TrajectoryConfig;
use crate::trajectory_config::MAX_STEP_TARGETS;

pub(crate) fn validate_trajectory(t: &TrajectoryConfig, file: &str) -> Result<(), ScenarioError> {
    match t {
        TrajectoryConfig::MicroboxEllipse {
            center,
            semi_axes,
            hold_s,
        } => {
            if !center.iter().all(|v| v.is_finite()) {
                return Err(invalid(
                    file,
                    "trajectory.center",
                    format!("{center:?}"),
                    "must be finite (m)",
                ));
            }
            for (i, a) in semi_axes.iter().enumerate() {
                positive(file, &format!("trajectory.semi_axes[{i}]"), *a, "m")?;
            }
            if !(hold_s.is_finite() && *hold_s >= 0.0) {
                return Err(invalid(file, "trajectory.hold_s", hold_s, "must be >= 0 s"));
            }
        }
        TrajectoryConfig::GuidedCircle(_) => {} // checked with the worm-driven rig
        TrajectoryConfig::XySteps(c) => {
            all_finite(file, "trajectory.start", &c.start, "m")?;
            if c.targets.is_empty() || c.targets.len() > MAX_STEP_TARGETS {
                return Err(invalid(
                    file,
                    "trajectory.targets",
                    c.targets.len(),
                    &format!("give 1..={MAX_STEP_TARGETS} targets [x, y] (m)"),
                ));
            }
            for (i, p) in c.targets.iter().enumerate() {
                all_finite(file, &format!("trajectory.targets[{i}]"), p, "m")?;
            }
            non_negative(file, "trajectory.hold_s", c.hold_s, "s")?;
            positive(file, "trajectory.dwell_s", c.dwell_s, "s")?;
        }
        TrajectoryConfig::SureshCircle(c) => {
            all_finite(file, "trajectory.center", &c.center, "m")?;
            positive(file, "trajectory.radius", c.radius, "m")?;
            positive(file, "trajectory.omega_rad_s", c.omega_rad_s, "rad/s")?;
        }
        TrajectoryConfig::Matsuoka(c) => {
            positive(file, "trajectory.tau1", c.tau1, "s")?;
            positive(file, "trajectory.tau2", c.tau2, "s")?;
            non_negative(file, "trajectory.beta", c.beta, "")?;
            non_negative(file, "trajectory.inhibition", c.inhibition, "")?;
            all_finite(file, "trajectory.c", &[c.c], "")?;
            all_finite(file, "trajectory.x0", &c.x0, "")?;
            all_finite(file, "trajectory.center", &c.center, "rad")?;
            all_finite(file, "trajectory.gain", &c.gain, "rad")?;
            if !(c.step_s.is_finite() && c.step_s > 0.0 && c.step_s <= 0.01) {
                return Err(invalid(
                    file,
                    "trajectory.step_s",
                    c.step_s,
                    "must be in (0, 0.01] s",
                ));
            }
            positive(file, "trajectory.duration_s", c.duration_s, "s")?;
        }
    }
    Ok(())
}
