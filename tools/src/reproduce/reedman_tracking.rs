//! Tracking of a paper-000 guided run against its path: the true tip against P(s), the
//! desired point, with the joint-reversal windows, lap progress and plant-truth counters; and
//! where on the circle a tangent push falls outside eq. (1)'s cone.

use super::reedman::REVERSAL_WINDOW_M;
use super::reedman_run::{self, RunResult};
use crate::error::ToolError;
use arm_model::{Arm, Vec2};
use controller::laws::p000_guided::{GuidedCircle, ReedmanConfig};
use scenarios::{Scenario, TrajectoryConfig};
use serde::Serialize;

/// Tracking of one guided run (true tip against P(s), the desired point).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tracking {
    /// Peak |P(s) - tip| (m).
    pub max_error_m: f64,
    /// Peak |e_x| (m).
    pub max_x_error_m: f64,
    /// Peak |e_y| (m).
    pub max_y_error_m: f64,
    /// RMS |e| over the run (m).
    pub rms_error_m: f64,
    /// Peak error of the tip the encoders report (the servo's own error, m).
    pub max_encoder_error_m: f64,
    /// Time at which the desired point completed the lap (s); None if it did not.
    pub lap_time_s: Option<f64>,
    /// Share of the lap the desired point completed within the run's fixed time.
    pub progress_fraction: f64,
    /// Share of the lap the true tip covered (angle about the centre).
    pub tip_progress_fraction: f64,
    /// Peak |e| within the joint-reversal windows (m).
    pub reversal_error_m: f64,
    /// Run length (s).
    pub duration_s: f64,
    /// Plant truth: periods with a joint moving against the sign of its link torque.
    pub motion_against_user_samples: u64,
    /// Plant truth: periods with a joint moving while released or |F_u| < F_u,min.
    pub motion_without_user_samples: u64,
    /// Controller events by kind.
    pub events: std::collections::BTreeMap<String, u64>,
    /// A fault that latched, if any.
    pub fault: Option<String>,
}

pub(super) fn circle_of(s: &Scenario) -> Result<(GuidedCircle, Arm), ToolError> {
    let Some(TrajectoryConfig::GuidedCircle(c)) = &s.trajectory else {
        return Err(ToolError::RunFailed(format!(
            "{}: not a guided_circle scenario",
            s.name
        )));
    };
    let arm = Arm::new(&s.arm);
    let (law, _) = ReedmanConfig::from_scenario(s, &format!("scenario {}", s.name))?;
    let circle = GuidedCircle::new(c, &arm, law.elbow)
        .map_err(|e| ToolError::RunFailed(format!("{}: {e}", s.name)))?;
    Ok((circle, arm))
}

/// The desired point's path parameter along the run, unwrapped (m, from the path's start).
fn progress(
    samples: &[reedman_run::Sample],
    circle: &GuidedCircle,
    of: impl Fn(&reedman_run::Sample) -> Vec2,
) -> Vec<f64> {
    let lap = circle.lap_length();
    let mut out = Vec::with_capacity(samples.len());
    let mut last: Option<f64> = None;
    for x in samples {
        let s = circle.nearest(of(x));
        let v = match last {
            None => s,
            Some(prev) => {
                let base = prev - prev.rem_euclid(lap);
                // The candidate nearest the previous value.
                [base + s - lap, base + s, base + s + lap].into_iter().fold(
                    f64::INFINITY,
                    |best, c| {
                        if (c - prev).abs() < (best - prev).abs() {
                            c
                        } else {
                            best
                        }
                    },
                )
            }
        };
        out.push(v);
        last = Some(v);
    }
    out
}

/// The tracking figures of one run.
pub fn tracking(r: &RunResult, s: &Scenario) -> Result<Tracking, ToolError> {
    let (circle, _) = circle_of(s)?;
    let lap = circle.lap_length();
    let laps = ReedmanConfig::from_scenario(s, &format!("scenario {}", s.name))?
        .0
        .laps;
    let refs = progress(&r.samples, &circle, |x| x.x_ref);
    let tips = progress(&r.samples, &circle, |x| x.tip);
    let s0 = refs.first().copied().unwrap_or(0.0);
    let reversals: Vec<f64> = circle.reversals().map(|(sr, _)| sr).collect();
    let in_window = |sv: f64| {
        reversals.iter().any(|&r0| {
            (-1..=(laps.ceil() as i64 + 1)).any(|k| {
                let r = r0 + k as f64 * lap;
                sv >= r - REVERSAL_WINDOW_M.0 && sv <= r + REVERSAL_WINDOW_M.1
            })
        })
    };
    let mut t = Tracking {
        max_error_m: 0.0,
        max_x_error_m: 0.0,
        max_y_error_m: 0.0,
        rms_error_m: 0.0,
        max_encoder_error_m: 0.0,
        lap_time_s: None,
        progress_fraction: 0.0,
        tip_progress_fraction: 0.0,
        reversal_error_m: 0.0,
        duration_s: r.samples.last().map(|x| x.t).unwrap_or(0.0),
        motion_against_user_samples: r.truth.motion_against_user,
        motion_without_user_samples: r.truth.motion_without_user,
        events: Default::default(),
        fault: r.fault.clone(),
    };
    let mut sum2 = 0.0;
    for (k, x) in r.samples.iter().enumerate() {
        let e = x.x_ref - x.tip;
        let n = e.norm();
        t.max_error_m = t.max_error_m.max(n);
        t.max_x_error_m = t.max_x_error_m.max(e[0].abs());
        t.max_y_error_m = t.max_y_error_m.max(e[1].abs());
        t.max_encoder_error_m = t.max_encoder_error_m.max((x.x_ref - x.tip_encoders).norm());
        sum2 += n * n;
        let done = (refs[k] - s0) / lap;
        t.progress_fraction = t.progress_fraction.max(done.min(1.0));
        t.tip_progress_fraction = t.tip_progress_fraction.max(((tips[k] - s0) / lap).min(1.0));
        if t.lap_time_s.is_none() && done >= 1.0 - 1e-6 {
            t.lap_time_s = Some(x.t);
        }
        if in_window(refs[k]) {
            t.reversal_error_m = t.reversal_error_m.max(n);
        }
    }
    if !r.samples.is_empty() {
        t.rms_error_m = (sum2 / r.samples.len() as f64).sqrt();
    }
    for e in &r.events {
        *t.events.entry(e.kind.clone()).or_insert(0) += 1;
    }
    Ok(t)
}

/// The share of the circle where a push along the tangent breaks eq. (1) for some joint.
pub(super) fn tangent_outside_cone(s: &Scenario) -> Result<f64, ToolError> {
    let (circle, arm) = circle_of(s)?;
    let n = 3600;
    let mut outside = 0;
    for k in 0..n {
        let sv = circle.lap_length() * k as f64 / n as f64;
        let pj = circle
            .joint(sv)
            .map_err(|e| ToolError::RunFailed(format!("{}: {e}", s.name)))?;
        let tau = arm.jacobian(pj.q).transpose() * circle.tangent(sv);
        if (0..2).any(|j| tau[j] * pj.dq_ds[j] <= 0.0) {
            outside += 1;
        }
    }
    Ok(outside as f64 / n as f64)
}
