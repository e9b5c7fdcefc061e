//! 000 Table 3, one worm-driven joint ([`WormJointTable`]), and its check: the plant emulator's
//! `[plant.dual_worm.joint]` and the guided law's model of the joint are both written in it, so
//! it lives here, in the vocabulary both crates share.

use crate::checks::{invalid, non_negative, positive};
use crate::error::ScenarioError;
use serde::{Deserialize, Serialize};

/// 000 Table 3: one dual-worm joint (the paper gives identical values for both joints, so one
/// table serves both). Index 0 of the pairs is the alpha worm, index 1 the beta worm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WormJointTable {
    /// J_theta: residual inertia inboard of the strain gauge (wheel + shaft + link root), kg m^2.
    pub j_theta: f64,
    /// C_ftheta: worm-wheel viscous damping (used as C_nn of eq. (3)), N m s/rad.
    pub c_theta: f64,
    /// r_theta: worm-wheel contact radius, m.
    pub r_theta: f64,
    /// J_alpha, J_beta: worm inertias (geared-motor rotor included), kg m^2.
    pub j_worm: [f64; 2],
    /// C_falpha, C_fbeta: worm viscous damping, N m s/rad.
    pub c_worm: [f64; 2],
    /// r_alpha, r_beta: worm contact radii, m.
    pub r_worm: [f64; 2],
    /// mu_s alpha, mu_s beta: static friction coefficients.
    pub mu_static: [f64; 2],
    /// mu_d alpha, mu_d beta: dynamic friction coefficients.
    pub mu_dynamic: [f64; 2],
    /// epsilon: friction constant of eqs. (6)-(7), rad/s (eps sin gamma is a joint speed).
    pub epsilon: f64,
    /// gamma: worm lead angle, rad.
    pub lead_angle: f64,
}

impl WormJointTable {
    /// The worm reduction N = r_theta / (r_worm tan gamma) of worm `w` (0 alpha, 1 beta):
    /// worm turns per wheel turn (73.39 with Table 3).
    pub fn reduction(&self, w: usize) -> f64 {
        self.r_theta / (self.r_worm[w.min(1)] * self.lead_angle.tan())
    }
}

fn each_positive(file: &str, field: &str, v: &[f64], unit: &str) -> Result<(), ScenarioError> {
    for (i, x) in v.iter().enumerate() {
        positive(file, &format!("{field}[{i}]"), *x, unit)?;
    }
    Ok(())
}

/// Checks a Table 3 set found at `at` (e.g. "plant.dual_worm.joint").
pub fn validate_worm_table(t: &WormJointTable, file: &str, at: &str) -> Result<(), ScenarioError> {
    positive(file, &format!("{at}.j_theta"), t.j_theta, "kg m^2")?;
    non_negative(file, &format!("{at}.c_theta"), t.c_theta, "N m s/rad")?;
    positive(file, &format!("{at}.r_theta"), t.r_theta, "m")?;
    each_positive(file, &format!("{at}.j_worm"), &t.j_worm, "kg m^2")?;
    for (i, c) in t.c_worm.iter().enumerate() {
        non_negative(file, &format!("{at}.c_worm[{i}]"), *c, "N m s/rad")?;
    }
    each_positive(file, &format!("{at}.r_worm"), &t.r_worm, "m")?;
    positive(file, &format!("{at}.epsilon"), t.epsilon, "rad/s")?;
    let g = t.lead_angle;
    if !(g.is_finite() && g > 0.0 && g < 0.5) {
        return Err(invalid(
            file,
            &format!("{at}.lead_angle"),
            g,
            "must be in (0, 0.5) rad (a worm's lead angle)",
        ));
    }
    for w in 0..2 {
        let (ms, md) = (t.mu_static[w], t.mu_dynamic[w]);
        if !(md.is_finite() && md > 0.0 && md <= ms && ms.is_finite()) {
            return Err(invalid(
                file,
                &format!("{at}.mu_dynamic[{w}]"),
                md,
                &format!("must be > 0 and <= mu_static[{w}] = {ms}"),
            ));
        }
        // 000 Sec. 2.1: the joint must not be back-drivable: mu > tan(gamma) for every coefficient.
        if md <= g.tan() {
            return Err(invalid(
                file,
                &format!("{at}.mu_dynamic[{w}]"),
                md,
                &format!(
                    "must exceed tan(lead_angle) = {:.5} so the worm self-locks (000 Sec. 2.1)",
                    g.tan()
                ),
            ));
        }
        if ms.atan() + g >= std::f64::consts::FRAC_PI_2 {
            return Err(invalid(
                file,
                &format!("{at}.mu_static[{w}]"),
                ms,
                "atan(mu) + lead_angle must stay below pi/2",
            ));
        }
    }
    Ok(())
}
