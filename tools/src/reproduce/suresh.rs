//! Paper 001 (Suresh et al.) on the emulated shank-foot arm: the computed-torque PID from
//! q(0) = (0.45, 0.25) rad (frame B) with tau_d cancelled (eq. (13) as printed) and with the
//! nominal law, and the computed-torque PD on the Matsuoka oscillator, with their plots.

use super::rows::{mean_std, window, Row};
use super::runner;
use crate::error::ToolError;
use crate::plot::{self, Chart, Series};
use serde::Serialize;
use std::path::Path;

/// One PID run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PidResult {
    /// |q_ref(0) − q(0)| (rad, Euclidean over both joints).
    pub initial_error_rad: f64,
    /// RMS of |q_ref − q| over the last 2 s (rad).
    pub final_rms_error_rad: f64,
    /// Largest |e_n| over t >= 5 s (rad).
    pub max_error_after_5s_rad: f64,
}

/// The Matsuoka run, measured on the knee over t >= 5 s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MatsuokaResult {
    /// Frequency of the knee's measured motion (Hz).
    pub frequency_hz: f64,
    /// Half peak-to-peak of the knee's measured motion (rad).
    pub amplitude_rad: f64,
    /// The oscillator's own output (the knee reference) over the same window.
    pub reference_frequency_hz: f64,
    pub reference_amplitude_rad: f64,
}

/// The Suresh part of `reproduction.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SureshResult {
    /// eq. (13) as printed: tau_d in the law.
    pub pid: PidResult,
    /// The nominal law: tau_d in the plant only.
    pub pid_nominal: PidResult,
    pub matsuoka: MatsuokaResult,
}

fn pid_result(rows: &[Row]) -> PidResult {
    let norm = |r: &Row| r.joint_error()[0].hypot(r.joint_error()[1]);
    let t_end = rows.last().map(|r| r.t).unwrap_or(0.0);
    let tail: Vec<f64> = window(rows, t_end - 2.0, t_end + 1.0)
        .map(|r| norm(r).powi(2))
        .collect();
    PidResult {
        initial_error_rad: rows.first().map(norm).unwrap_or(f64::NAN),
        final_rms_error_rad: (tail.iter().sum::<f64>() / tail.len().max(1) as f64).sqrt(),
        max_error_after_5s_rad: window(rows, 5.0, t_end + 1.0)
            .map(|r| r.joint_error()[0].abs().max(r.joint_error()[1].abs()))
            .fold(0.0, f64::max),
    }
}

/// Frequency (upward crossings of the mean, interpolated) and half peak-to-peak of `v(t)`.
pub fn frequency_amplitude(samples: &[(f64, f64)]) -> (f64, f64) {
    let (mean, _) = mean_std(samples.iter().map(|s| s.1));
    let mut ups = Vec::new();
    for w in samples.windows(2) {
        let (a, b) = (w[0].1 - mean, w[1].1 - mean);
        if a < 0.0 && b >= 0.0 {
            ups.push(w[0].0 + (w[1].0 - w[0].0) * (-a) / (b - a));
        }
    }
    let freq = if ups.len() >= 2 {
        (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0])
    } else {
        f64::NAN
    };
    let lo = samples.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
    let hi = samples
        .iter()
        .map(|s| s.1)
        .fold(f64::NEG_INFINITY, f64::max);
    (freq, 0.5 * (hi - lo))
}

fn joint_error_plot(path: &Path, title: &str, rows: &[Row]) -> Result<(), ToolError> {
    let s = |name: &str, j: usize| Series {
        name: name.to_string(),
        points: rows.iter().map(|r| (r.t, r.joint_error()[j])).collect(),
    };
    plot::draw(
        path,
        &Chart::new(title, "t (s)", "q_ref - q (rad)"),
        &[s("knee e1", 0), s("ankle e2", 1)],
    )
}

/// Runs the three Suresh scenarios into `out/suresh/`.
pub fn reproduce(out: &Path, hil: bool) -> Result<SureshResult, ToolError> {
    let base = out.join("suresh");
    let dir = base.join("pid");
    let (_, rows) = runner::run("suresh-pid", &dir, hil)?;
    let pid = pid_result(&rows);
    joint_error_plot(
        &dir.join("errors.png"),
        "CT PID, tau_d in the law (001 eq. 13): joint errors",
        &rows,
    )?;
    let dir = base.join("pid-nominal");
    let (_, rows_n) = runner::run("suresh-pid-nominal", &dir, hil)?;
    let pid_nominal = pid_result(&rows_n);
    joint_error_plot(
        &dir.join("errors.png"),
        "CT PID, nominal law (tau_d in the plant only): joint errors",
        &rows_n,
    )?;
    let tip = |rows: &[Row], name: &str| Series {
        name: name.to_string(),
        points: rows.iter().map(|r| (r.x[0], r.x[1])).collect(),
    };
    plot::draw(
        &base.join("pid_path.png"),
        &Chart::new(
            "CT PID on the corrected circle (errata 001-1): tip path",
            "x (m)",
            "y (m)",
        ),
        &[
            Series {
                name: "desired".to_string(),
                points: rows.iter().map(|r| (r.x_ref[0], r.x_ref[1])).collect(),
            },
            tip(&rows, "actual, tau_d in the law"),
            tip(&rows_n, "actual, nominal law"),
        ],
    )?;
    let dir = base.join("matsuoka");
    let (_, rows) = runner::run("suresh-matsuoka", &dir, hil)?;
    let tail: Vec<&Row> = window(&rows, 5.0, f64::INFINITY).collect();
    let (f, a) = frequency_amplitude(&tail.iter().map(|r| (r.t, r.q[0])).collect::<Vec<_>>());
    let (fr, ar) = frequency_amplitude(&tail.iter().map(|r| (r.t, r.q_ref[0])).collect::<Vec<_>>());
    let s = |name: &str, f: &dyn Fn(&Row) -> f64| Series {
        name: name.to_string(),
        points: rows.iter().map(|r| (r.t, f(r))).collect(),
    };
    plot::draw(
        &dir.join("joints.png"),
        &Chart::new(
            "CT PD on the Matsuoka oscillator (S1): joints (frame A)",
            "t (s)",
            "angle (rad)",
        ),
        &[
            s("knee reference", &|r| r.q_ref[0]),
            s("knee", &|r| r.q[0]),
            s("ankle reference", &|r| r.q_ref[1]),
            s("ankle", &|r| r.q[1]),
        ],
    )?;
    Ok(SureshResult {
        pid,
        pid_nominal,
        matsuoka: MatsuokaResult {
            frequency_hz: f,
            amplitude_rad: a,
            reference_frequency_hz: fr,
            reference_amplitude_rad: ar,
        },
    })
}
