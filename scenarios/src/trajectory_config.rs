//! Settings of the trajectories of papers 001 and 002 beyond the Micro-Box ellipse: the XY
//! step targets of 002 Figs. 7-10, Suresh's corrected circle (errata 001-1), and the Matsuoka
//! oscillator (001, SEEDS-SPEC §2.2).

use crate::angle_frame::AngleFrame;
use serde::{Deserialize, Serialize};

/// The most step targets an `xy_steps` trajectory holds (fixed storage in the controller).
pub const MAX_STEP_TARGETS: usize = 8;

/// `kind = "xy_steps"`: from `start`, a step to each target in turn, each held for `dwell_s`
/// and followed by a step back to `start` held for `dwell_s` (so every step starts from
/// `start`, as in 002 Figs. 7-10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct XyStepsConfig {
    /// Start point (m); (0.24, 0) in the paper.
    pub start: [f64; 2],
    /// Targets (m), at most [`MAX_STEP_TARGETS`].
    pub targets: Vec<[f64; 2]>,
    /// Rest at `start` before the first step (s).
    pub hold_s: f64,
    /// How long each target and each return is held (s).
    pub dwell_s: f64,
}

/// `kind = "suresh_circle"`: x = cx + r sin(omega t), y = cy − r cos(omega t) (001 eq. (10)
/// corrected per errata 001-1: every constant divided by 10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SureshCircleConfig {
    /// Centre (m); (0.05, −0.35) corrected.
    pub center: [f64; 2],
    /// Radius (m); 0.033 corrected.
    pub radius: f64,
    /// omega (rad/s); 1 in the paper (t in s).
    #[serde(default = "one")]
    pub omega_rad_s: f64,
}

fn one() -> f64 {
    1.0
}

/// `kind = "matsuoka"`: the two-neuron Matsuoka oscillator (standard form, SEEDS-SPEC §2.2),
/// q_d,n = center_n + gain_n y_out, y_out = [x1]+ − [x2]+.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatsuokaConfig {
    /// Rise time constant tau1 (s).
    pub tau1: f64,
    /// Adaptation time constant tau2 (s).
    pub tau2: f64,
    /// Self-inhibition beta.
    pub beta: f64,
    /// Mutual inhibition (the paper's gamma; Matsuoka's a).
    pub inhibition: f64,
    /// Tonic input c (sets the amplitude).
    pub c: f64,
    /// Initial (x1, v1, x2, v2).
    pub x0: [f64; 4],
    /// Joint angles the output oscillates about (rad), in `center_frame`.
    pub center: [f64; 2],
    /// Frame of `center` (converted to frame A on load).
    #[serde(default)]
    pub center_frame: AngleFrame,
    /// Output gain per joint (rad per unit of y_out).
    pub gain: [f64; 2],
    /// Integration step of the oscillator (s).
    #[serde(default = "default_matsuoka_step")]
    pub step_s: f64,
    /// Length of one run (s).
    pub duration_s: f64,
}

fn default_matsuoka_step() -> f64 {
    1e-4
}
