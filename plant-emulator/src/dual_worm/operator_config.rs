//! The virtual operator at 000's handle (`[plant.operator]`): how it pushes, when it lets go,
//! and the validation of its script. Part of the worm-driven rigs' config (`config.rs`).

use scenarios::checks::{invalid, non_negative};
use scenarios::ScenarioError;
use serde::{Deserialize, Serialize};

/// How the virtual operator chooses the direction of the push.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PushRule {
    /// Along the pointer the controller publishes (a trained user, or the paper's handle).
    Pointer,
    /// Along the path tangent at the nearest path point (what an untrained user does).
    Tangent,
    /// Against the path tangent.
    Against,
    /// Along `fixed_direction`.
    Fixed,
}

/// `[plant.operator]`: the virtual person at the handle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorConfig {
    /// Direction rule.
    pub push: PushRule,
    /// The direction for `push = "fixed"` (any length; normalised).
    #[serde(default)]
    pub fixed_direction: Option<[f64; 2]>,
    /// Force magnitude keyframes `[t_s, newtons]`, linear in between, held after the last.
    pub force_profile: Vec<[f64; 2]>,
    /// Release / re-grip intervals `[t_release_s, t_regrip_s]`: the push ramps down over
    /// `release_ramp_s`, then the dead-man switch opens; at t_regrip it closes and the push
    /// ramps back up over the same time.
    #[serde(default)]
    pub releases: Vec<[f64; 2]>,
    /// How long a hand takes to relax or to build up its push (s).
    pub release_ramp_s: f64,
    /// Time constant with which the push direction turns toward the rule's direction (s).
    pub turn_time_constant_s: f64,
    /// Direction at t = 0 (default: the rule's direction at once).
    #[serde(default)]
    pub initial_direction: Option<[f64; 2]>,
}

/// Checks `[plant.operator]`.
pub fn validate_operator(o: &OperatorConfig, file: &str) -> Result<(), ScenarioError> {
    if o.push == PushRule::Fixed {
        match o.fixed_direction {
            Some(d) if d.iter().all(|v| v.is_finite()) && d[0].hypot(d[1]) > 1e-9 => {}
            other => {
                return Err(invalid(
                    file,
                    "plant.operator.fixed_direction",
                    format!("{other:?}"),
                    "push = \"fixed\" needs fixed_direction = [x, y], finite and not zero",
                ))
            }
        }
    }
    if o.force_profile.is_empty() {
        return Err(invalid(
            file,
            "plant.operator.force_profile",
            "[]",
            "needs at least one [t_s, newtons] keyframe",
        ));
    }
    let mut last_t = f64::NEG_INFINITY;
    for (i, k) in o.force_profile.iter().enumerate() {
        let (t, f) = (k[0], k[1]);
        if !(t.is_finite() && t >= 0.0 && t > last_t) {
            return Err(invalid(
                file,
                &format!("plant.operator.force_profile[{i}][0]"),
                t,
                "times must be finite, >= 0 and increasing",
            ));
        }
        if !(f.is_finite() && (0.0..=500.0).contains(&f)) {
            return Err(invalid(
                file,
                &format!("plant.operator.force_profile[{i}][1]"),
                f,
                "must be 0..=500 N",
            ));
        }
        last_t = t;
    }
    let mut last_end = f64::NEG_INFINITY;
    for (i, r) in o.releases.iter().enumerate() {
        if !(r[0].is_finite() && r[1].is_finite() && r[0] >= 0.0 && r[1] > r[0] && r[0] > last_end)
        {
            return Err(invalid(
                file,
                &format!("plant.operator.releases[{i}]"),
                format!("{r:?}"),
                "must be [t_release, t_regrip] with 0 <= t_release < t_regrip, after the previous interval",
            ));
        }
        last_end = r[1];
    }
    non_negative(file, "plant.operator.release_ramp_s", o.release_ramp_s, "s")?;
    non_negative(
        file,
        "plant.operator.turn_time_constant_s",
        o.turn_time_constant_s,
        "s",
    )?;
    if let Some(d) = o.initial_direction {
        if !(d.iter().all(|v| v.is_finite()) && d[0].hypot(d[1]) > 1e-9) {
            return Err(invalid(
                file,
                "plant.operator.initial_direction",
                format!("{d:?}"),
                "must be finite and not zero",
            ));
        }
    }
    Ok(())
}
