//! Paper 002 (Micro-Box 2000) on the emulated rig: Table 3 for Methods 1-3 on the eq. (4.1)
//! ellipse, and the XY step tests of Figs. 7-10, with their plots.

use super::rows::{mean_std, window, Row};
use super::runner;
use crate::error::ToolError;
use crate::plot::{self, Chart, Series};
use scenarios::TrajectoryConfig;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Table 3's quantities of one method (m): signed mean and population std of x_ref − x over
/// the moving part of the trajectory (after the 1 s hold, one period of eq. (4.1)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MethodResult {
    pub x_err_m: f64,
    pub y_err_m: f64,
    pub x_std_m: f64,
    pub y_std_m: f64,
    pub max_error_m: f64,
}

/// One XY step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepResult {
    pub target_x_m: f64,
    pub target_y_m: f64,
    /// Mean |x_ref − x| over the last 0.1 s of the step's dwell (encoder-derived tip, m).
    pub final_error_m: f64,
    /// From the step until |x_ref − x| stays within 2 % of the step's length (s); None if never.
    pub settling_time_s: Option<f64>,
}

/// The whole Micro-Box part of `reproduction.json`.
#[derive(Debug, Clone, Serialize)]
pub struct MicroboxResult {
    pub methods: BTreeMap<String, MethodResult>,
    pub steps: Vec<StepResult>,
    /// Velocity estimator and law variant of each run, as the summaries report them.
    pub runs: BTreeMap<String, String>,
}

/// The paper's Table 3 (m): (x_err, y_err, x_std, y_std) for Methods 1, 2, 3.
pub const TABLE3: [(f64, f64, f64, f64); 3] = [
    (0.00053, -0.00021, 0.001173, 0.001693),
    (0.000618, -0.00036, 0.000798, 0.000878),
    (5.9284e-5, 2.0219e-5, 0.000545, 0.0008299),
];

fn method_result(rows: &[Row], hold: f64) -> MethodResult {
    let t1 = hold + core::f64::consts::TAU;
    let w: Vec<&Row> = window(rows, hold, t1 + 1e-6).collect();
    let (x_err_m, x_std_m) = mean_std(w.iter().map(|r| r.tip_error()[0]));
    let (y_err_m, y_std_m) = mean_std(w.iter().map(|r| r.tip_error()[1]));
    let max_error_m = w
        .iter()
        .map(|r| r.tip_error()[0].hypot(r.tip_error()[1]))
        .fold(0.0, f64::max);
    MethodResult {
        x_err_m,
        y_err_m,
        x_std_m,
        y_std_m,
        max_error_m,
    }
}

fn path_plots(dir: &Path, label: &str, rows: &[Row]) -> Result<(), ToolError> {
    let desired = Series {
        name: "desired".to_string(),
        points: rows.iter().map(|r| (r.x_ref[0], r.x_ref[1])).collect(),
    };
    let actual = Series {
        name: "actual (encoders)".to_string(),
        points: rows.iter().map(|r| (r.x[0], r.x[1])).collect(),
    };
    let title = format!("{label}: workspace path (cf. 002 Figs. 14-16)");
    plot::draw(
        &dir.join("path.png"),
        &Chart::new(&title, "x (m)", "y (m)"),
        &[desired, actual],
    )?;
    let ex = Series {
        name: "x_ref - x".to_string(),
        points: rows.iter().map(|r| (r.t, r.tip_error()[0] * 1e3)).collect(),
    };
    let ey = Series {
        name: "y_ref - y".to_string(),
        points: rows.iter().map(|r| (r.t, r.tip_error()[1] * 1e3)).collect(),
    };
    let title = format!("{label}: tip error (cf. 002 Figs. 20-22)");
    plot::draw(
        &dir.join("errors.png"),
        &Chart::new(&title, "t (s)", "error (mm)"),
        &[ex, ey],
    )
}

/// Runs Methods 1-3 and the step tests into `out/microbox/`.
pub fn reproduce(out: &Path, hil: bool) -> Result<MicroboxResult, ToolError> {
    let base = out.join("microbox");
    let mut methods = BTreeMap::new();
    let mut runs = BTreeMap::new();
    for m in 1..=3 {
        let name = format!("microbox-method{m}");
        let dir = base.join(format!("method{m}"));
        let (scenario, rows) = runner::run(&name, &dir, hil)?;
        let hold = match &scenario.trajectory {
            Some(TrajectoryConfig::MicroboxEllipse { hold_s, .. }) => *hold_s,
            _ => 0.0,
        };
        methods.insert(m.to_string(), method_result(&rows, hold));
        runs.insert(name, describe(&scenario));
        path_plots(&dir, &format!("Method {m}"), &rows)?;
    }
    let dir = base.join("steps");
    let (scenario, rows) = runner::run("microbox-steps", &dir, hil)?;
    runs.insert("microbox-steps".to_string(), describe(&scenario));
    let steps = match &scenario.trajectory {
        Some(TrajectoryConfig::XySteps(c)) => step_results(&rows, c),
        _ => Vec::new(),
    };
    step_plots(&dir, &rows)?;
    Ok(MicroboxResult {
        methods,
        steps,
        runs,
    })
}

fn describe(s: &scenarios::Scenario) -> String {
    format!(
        "{}, velocity {}, plant {:?}",
        s.controller.law,
        s.controller.velocity.describe(),
        s.plant.model
    )
    .to_lowercase()
}

fn step_results(rows: &[Row], c: &scenarios::XyStepsConfig) -> Vec<StepResult> {
    c.targets
        .iter()
        .enumerate()
        .map(|(i, target)| {
            let t0 = c.hold_s + 2.0 * i as f64 * c.dwell_s;
            let t1 = t0 + c.dwell_s;
            let seg: Vec<&Row> = window(rows, t0, t1).collect();
            let err = |r: &Row| r.tip_error()[0].hypot(r.tip_error()[1]);
            let tail: Vec<f64> = window(rows, t1 - 0.1, t1).map(err).collect();
            let final_error_m = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
            let size = (target[0] - c.start[0]).hypot(target[1] - c.start[1]);
            let band = 0.02 * size;
            let last_out = seg.iter().rposition(|r| err(r) > band);
            let settling_time_s = match last_out {
                None => Some(0.0),
                Some(k) if k + 1 < seg.len() => Some(seg[k + 1].t - t0),
                Some(_) => None,
            };
            StepResult {
                target_x_m: target[0],
                target_y_m: target[1],
                final_error_m,
                settling_time_s,
            }
        })
        .collect()
}

fn step_plots(dir: &Path, rows: &[Row]) -> Result<(), ToolError> {
    let s = |name: &str, f: &dyn Fn(&Row) -> f64| Series {
        name: name.to_string(),
        points: rows.iter().map(|r| (r.t, f(r))).collect(),
    };
    plot::draw(
        &dir.join("steps_xy.png"),
        &Chart::new(
            "XY steps from (0.24, 0), Method 1 (cf. 002 Figs. 7-10)",
            "t (s)",
            "position (m)",
        ),
        &[
            s("x_ref", &|r| r.x_ref[0]),
            s("x", &|r| r.x[0]),
            s("y_ref", &|r| r.x_ref[1]),
            s("y", &|r| r.x[1]),
        ],
    )?;
    plot::draw(
        &dir.join("path.png"),
        &Chart::new("XY steps: workspace path", "x (m)", "y (m)"),
        &[Series {
            name: "actual (encoders)".to_string(),
            points: rows.iter().map(|r| (r.x[0], r.x[1])).collect(),
        }],
    )
}
