//! The figures of paper 000 for one guided run (Fig. 9 path, Fig. 10 x(t) and y(t), Fig. 11
//! errors, Fig. 12 user force from the gauges) and the run's truth as CSV.

use super::reedman_run::RunResult;
use crate::error::ToolError;
use crate::plot::{self, Chart, Series};
use scenarios::{Scenario, TrajectoryConfig};
use std::io::Write;
use std::path::Path;

/// Every n-th sample goes into the plots (1 kHz runs of a minute are 60000 samples).
const PLOT_EVERY: usize = 10;

fn series(
    name: &str,
    r: &RunResult,
    f: impl Fn(&super::reedman_run::Sample) -> (f64, f64),
) -> Series {
    Series {
        name: name.to_string(),
        points: r.samples.iter().step_by(PLOT_EVERY).map(f).collect(),
    }
}

/// Writes fig9_path.png, fig10_xy.png, fig11_errors.png and fig12_force.png into `dir`.
pub fn figures(dir: &Path, s: &Scenario, r: &RunResult) -> Result<(), ToolError> {
    let c = match &s.trajectory {
        Some(TrajectoryConfig::GuidedCircle(c)) => [c.center[0], c.center[1]],
        _ => [0.0, 0.0],
    };
    let title9 = format!("{}: Fig. 9, path (mm)", s.name);
    let start = r
        .samples
        .first()
        .map(|x| (x.x_ref[0] * 1e3, x.x_ref[1] * 1e3))
        .unwrap_or((0.0, 0.0));
    let start_mark = Series {
        name: "start".to_string(),
        points: (0..=16)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 16.0;
                (start.0 + 0.8 * a.cos(), start.1 + 0.8 * a.sin())
            })
            .collect(),
    };
    let mut chart = Chart::new(&title9, "x (mm)", "y (mm)");
    chart.size = (900, 900);
    plot::draw(
        &dir.join("fig9_path.png"),
        &chart,
        &[
            series("desired P(s)", r, |x| (x.x_ref[0] * 1e3, x.x_ref[1] * 1e3)),
            series("actual (true tip)", r, |x| (x.tip[0] * 1e3, x.tip[1] * 1e3)),
            start_mark,
        ],
    )?;
    let title10 = format!("{}: Fig. 10, x(t) and y(t) about the centre (mm)", s.name);
    plot::draw(
        &dir.join("fig10_xy.png"),
        &Chart::new(&title10, "t (s)", "mm"),
        &[
            series("x desired", r, |x| (x.t, (x.x_ref[0] - c[0]) * 1e3)),
            series("x actual", r, |x| (x.t, (x.tip[0] - c[0]) * 1e3)),
            series("y desired", r, |x| (x.t, (x.x_ref[1] - c[1]) * 1e3)),
            series("y actual", r, |x| (x.t, (x.tip[1] - c[1]) * 1e3)),
        ],
    )?;
    let title11 = format!("{}: Fig. 11, tip error P(s) - tip (mm)", s.name);
    plot::draw(
        &dir.join("fig11_errors.png"),
        &Chart::new(&title11, "t (s)", "mm"),
        &[
            series("e_x", r, |x| (x.t, (x.x_ref[0] - x.tip[0]) * 1e3)),
            series("e_y", r, |x| (x.t, (x.x_ref[1] - x.tip[1]) * 1e3)),
            series("|e| encoder side", r, |x| {
                (x.t, (x.x_ref - x.tip_encoders).norm() * 1e3)
            }),
        ],
    )?;
    let title12 = format!(
        "{}: Fig. 12, user force from the gauges, J^-T tau_act (N)",
        s.name
    );
    plot::draw(
        &dir.join("fig12_force.png"),
        &Chart::new(&title12, "t (s)", "N"),
        &[
            series("F_x (gauges)", r, |x| (x.t, x.force_from_gauges[0])),
            series("F_y (gauges)", r, |x| (x.t, x.force_from_gauges[1])),
            series("|F_u| at the handle", r, |x| (x.t, x.force.norm())),
        ],
    )?;
    Ok(())
}

/// Writes every sample (truth beside what the controller saw) to `path`.
pub fn write_csv(path: &Path, r: &RunResult) -> Result<(), ToolError> {
    let err = |e: std::io::Error| ToolError::File {
        file: path.display().to_string(),
        reason: e.to_string(),
    };
    let f = std::fs::File::create(path).map_err(err)?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
    writeln!(
        w,
        "t_s,x_ref,y_ref,x,y,x_enc,y_enc,fx,fy,fx_gauges,fy_gauges,pointer_x,pointer_y,gripped,drive1,drive2,tau_act1,tau_act2,m_a1,m_b1,m_a2,m_b2"
    )
    .map_err(err)?;
    for x in &r.samples {
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            x.t,
            x.x_ref[0],
            x.x_ref[1],
            x.tip[0],
            x.tip[1],
            x.tip_encoders[0],
            x.tip_encoders[1],
            x.force[0],
            x.force[1],
            x.force_from_gauges[0],
            x.force_from_gauges[1],
            x.pointer[0],
            x.pointer[1],
            u8::from(x.gripped),
            x.drive_motion[0],
            x.drive_motion[1],
            x.tau_act[0],
            x.tau_act[1],
            x.motor[0],
            x.motor[1],
            x.motor[2],
            x.motor[3]
        )
        .map_err(err)?;
    }
    w.flush().map_err(err)
}
