//! Offline replay: a torque profile in, the rigid arm's exact trajectory out (no sensor
//! quantization), so the model can be checked against an independent rigid-body engine.
//!
//! `TAU.csv`: header `t,tau1,tau2`; row i's torque acts on [t_i, t_{i+1}).
//! `TRAJ.csv`: header `t,q1,q2,dq1,dq2`; row i is the state at t_i (row 0 = x0). Numbers are
//! printed in Rust's shortest round-trip form, so they parse back to the same f64.

use crate::error::PlantError;
use arm_model::{Arm, ArmParams, ArmState, Vec2};
use std::path::Path;

/// Largest integration sub-step (s) of the replay.
pub const MAX_SUBSTEP_S: f64 = 1.0e-4;

/// One row of a torque profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueRow {
    pub t: f64,
    pub tau: [f64; 2],
}

/// Reads and checks a torque profile: header `t,tau1,tau2`, finite values, strictly increasing t.
pub fn read_torques(path: &Path) -> Result<Vec<TorqueRow>, PlantError> {
    let file = path.display().to_string();
    let bad = |reason: String| PlantError::Input {
        file: file.clone(),
        reason,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| bad(format!("cannot read: {e}")))?;
    let headers = reader
        .headers()
        .map_err(|e| bad(format!("cannot read the header: {e}")))?
        .clone();
    let names: Vec<&str> = headers.iter().collect();
    if names != ["t", "tau1", "tau2"] {
        return Err(bad(format!(
            "header is `{}`; it must be exactly `t,tau1,tau2`",
            names.join(",")
        )));
    }
    let mut rows = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let line = i + 2;
        let record = record.map_err(|e| bad(format!("line {line}: {e}")))?;
        let mut v = [0.0f64; 3];
        for (j, field) in ["t", "tau1", "tau2"].iter().enumerate() {
            let text = record.get(j).unwrap_or("");
            v[j] = text
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    bad(format!(
                        "line {line}, column `{field}`: `{text}` is not a finite number"
                    ))
                })?;
        }
        if let Some(prev) = rows.last().map(|r: &TorqueRow| r.t) {
            if v[0] <= prev {
                return Err(bad(format!(
                    "line {line}, column `t`: {} does not increase (previous {prev}); times must be strictly increasing",
                    v[0]
                )));
            }
        }
        rows.push(TorqueRow {
            t: v[0],
            tau: [v[1], v[2]],
        });
    }
    if rows.is_empty() {
        return Err(bad("no data rows".to_string()));
    }
    Ok(rows)
}

/// Parses `Q1,Q2,DQ1,DQ2`.
pub fn parse_x0(text: &str) -> Result<ArmState, PlantError> {
    let bad = || PlantError::Input {
        file: "--x0".to_string(),
        reason: format!("`{text}` must be four finite numbers Q1,Q2,DQ1,DQ2 (rad, rad/s)"),
    };
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect::<Option<Vec<f64>>>()
        .ok_or_else(bad)?;
    if v.len() != 4 {
        return Err(bad());
    }
    Ok(ArmState {
        q: Vec2::new(v[0], v[1]),
        dq: Vec2::new(v[2], v[3]),
    })
}

/// The states at every row's time: row 0 is `x0`, row i+1 follows from row i's torque held
/// over [t_i, t_{i+1}) in RK4 sub-steps of at most [`MAX_SUBSTEP_S`].
pub fn replay(params: &ArmParams, rows: &[TorqueRow], x0: ArmState) -> Vec<(f64, ArmState)> {
    let arm = Arm::new(params);
    let mut out = Vec::with_capacity(rows.len());
    let mut state = x0;
    for (i, row) in rows.iter().enumerate() {
        out.push((row.t, state));
        if let Some(next) = rows.get(i + 1) {
            let dt = next.t - row.t;
            let n_sub = (dt / MAX_SUBSTEP_S - 1e-9).ceil().max(1.0) as u32;
            state = arm.integrate(state, Vec2::new(row.tau[0], row.tau[1]), dt, n_sub);
        }
    }
    out
}

/// Writes `t,q1,q2,dq1,dq2` with round-trip-exact numbers.
pub fn write_trajectory(path: &Path, states: &[(f64, ArmState)]) -> Result<(), PlantError> {
    let out_err = |e: std::io::Error| PlantError::Output {
        file: path.display().to_string(),
        reason: e.to_string(),
    };
    let mut text = String::with_capacity(states.len() * 96 + 32);
    text.push_str("t,q1,q2,dq1,dq2\n");
    for (t, s) in states {
        // f64's Display is the shortest string that parses back to the same value.
        text.push_str(&format!(
            "{t},{},{},{},{}\n",
            s.q[0], s.q[1], s.dq[0], s.dq[1]
        ));
    }
    std::fs::write(path, text).map_err(out_err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn x0_must_be_four_finite_numbers() {
        assert!(parse_x0("0.1,0.2,0,0").is_ok());
        assert!(parse_x0("0.1,0.2,0").is_err());
        assert!(parse_x0("0.1,nan,0,0").is_err());
        assert!(parse_x0("a,b,c,d").is_err());
    }

    #[test]
    fn row_zero_is_the_initial_state_and_printing_round_trips() {
        let params =
            ArmParams::from_toml_str(scenarios::builtin_arm("suresh").unwrap(), "suresh.toml")
                .unwrap();
        let rows: Vec<TorqueRow> = (0..11)
            .map(|i| TorqueRow {
                t: i as f64 * 1e-3,
                tau: [0.5, -0.1],
            })
            .collect();
        let x0 = parse_x0("0.3,0.2,0,0").unwrap();
        let states = replay(&params, &rows, x0);
        assert_eq!(states.len(), rows.len());
        assert_eq!(states[0].1, x0);
        assert_ne!(states[10].1, x0);
        let dir = std::env::temp_dir().join(format!("armloop-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("traj.csv");
        write_trajectory(&path, &states).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let last = text.lines().last().unwrap();
        let q1: f64 = last.split(',').nth(1).unwrap().parse().unwrap();
        assert_eq!(q1.to_bits(), states[10].1.q[0].to_bits());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_bad_header_is_named() {
        let dir = std::env::temp_dir().join(format!("armloop-replay-h-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("tau.csv");
        std::fs::write(&path, "time,tau1,tau2\n0,0,0\n").unwrap();
        let e = read_torques(&path).unwrap_err().to_string();
        assert!(e.contains("tau.csv") && e.contains("t,tau1,tau2"), "{e}");
        std::fs::write(&path, "t,tau1,tau2\n0,0,0\n0,1,x\n").unwrap();
        let e = read_torques(&path).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("tau2"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
