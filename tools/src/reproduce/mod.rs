//! `armloop reproduce <microbox|suresh|all> [--out DIR] [--hil]`: the experiments of papers
//! 002 (Micro-Box 2000, Table 3 and Figs. 7-10) and 001 (Suresh et al.) on the emulated rigs,
//! offline by default or through the real daemons with `--hil`; a table beside the papers'
//! own numbers, PNG plots per run, and `reproduction.json`.

pub mod microbox;
pub mod reedman;
pub mod reedman_plots;
pub mod reedman_render;
pub mod reedman_reversal;
pub mod reedman_run;
pub mod reedman_static;
pub mod reedman_tracking;
pub mod rows;
pub mod runner;
pub mod suresh;

use crate::error::ToolError;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Which paper's experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    Microbox,
    Suresh,
    /// 000: the dual-worm arm (guided circle, static test, reversals, safety counters).
    Reedman,
    All,
}

/// `reproduction.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Reproduction {
    /// "offline" or "hil".
    pub mode: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub microbox: Option<microbox::MicroboxResult>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub suresh: Option<suresh::SureshResult>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reedman: Option<reedman::ReedmanResult>,
    /// Every run through the daemons, each attempt with why it was retried (`--hil` only).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub hil_attempts: Vec<runner::HilAttempt>,
}

/// Runs the experiments into `out` and writes `reproduction.json` there.
pub fn reproduce(which: Which, out: &Path, hil: bool) -> Result<Reproduction, ToolError> {
    std::fs::create_dir_all(out).map_err(|e| ToolError::File {
        file: out.display().to_string(),
        reason: e.to_string(),
    })?;
    let r = Reproduction {
        mode: if hil { "hil" } else { "offline" }.to_string(),
        microbox: matches!(which, Which::Microbox | Which::All)
            .then(|| microbox::reproduce(out, hil))
            .transpose()?,
        suresh: matches!(which, Which::Suresh | Which::All)
            .then(|| suresh::reproduce(out, hil))
            .transpose()?,
        reedman: matches!(which, Which::Reedman | Which::All)
            .then(|| reedman::reproduce(out, hil))
            .transpose()?,
        hil_attempts: runner::take_attempts(),
    };
    let text = serde_json::to_string_pretty(&r).map_err(|e| ToolError::File {
        file: "reproduction.json".to_string(),
        reason: e.to_string(),
    })?;
    crate::run_dir::write(out, "reproduction.json", &text)?;
    Ok(r)
}

fn mm(v: f64) -> String {
    format!("{:+.3}", v * 1e3)
}

/// The table printed at the end, beside the papers' numbers.
pub fn render(r: &Reproduction, dir: &str) -> String {
    let mut s = format!("armloop reproduce ({}) → {dir}\n", r.mode);
    if let Some(m) = &r.microbox {
        s += "\n002 Micro-Box, Table 3 (mm; error = ref − actual from the encoders, over the 2 pi s after the 1 s hold)\n";
        s += "  quantity   Method 1 paper / here    Method 2 paper / here    Method 3 paper / here\n";
        let names = ["x_err", "y_err", "x_std", "y_std"];
        for (k, name) in names.iter().enumerate() {
            s += &format!("  {name:<8}");
            for (i, p) in microbox::TABLE3.iter().enumerate() {
                let paper = [p.0, p.1, p.2, p.3][k];
                let here = m
                    .methods
                    .get(&(i + 1).to_string())
                    .map(|v| [v.x_err_m, v.y_err_m, v.x_std_m, v.y_std_m][k])
                    .unwrap_or(f64::NAN);
                s += &format!("   {:>9} / {:>9}", mm(paper), mm(here));
            }
            s += "\n";
        }
        s += "\n002 Figs. 7-10, XY steps from (0.24, 0) with Method 1 (paper: all targets reached; no numbers)\n";
        for st in &m.steps {
            s += &format!(
                "  target ({:+.2}, {:+.2}) m: final error {:.3} mm, settling (2 %) {}\n",
                st.target_x_m,
                st.target_y_m,
                st.final_error_m * 1e3,
                st.settling_time_s
                    .map(|t| format!("{t:.3} s"))
                    .unwrap_or_else(|| "not settled".to_string())
            );
        }
    }
    if let Some(su) = &r.suresh {
        s += "\n001 Suresh (the paper prints no numbers; SEEDS-SPEC v06: ~1e-11 rad with tau_d cancelled, ~0.02 rad residual without)\n";
        for (label, p) in [
            ("CT PID, tau_d in the law (eq. 13)", &su.pid),
            ("CT PID, nominal law", &su.pid_nominal),
        ] {
            s += &format!(
                "  {label:<34} initial error {:.4} rad, final RMS (last 2 s) {:.2e} rad, max |e| after 5 s {:.2e} rad\n",
                p.initial_error_rad, p.final_rms_error_rad, p.max_error_after_5s_rad
            );
        }
        let mt = &su.matsuoka;
        s += &format!(
            "  Matsuoka S1 (SEEDS-SPEC: 1.121 Hz)  knee {:.4} Hz, amplitude {:.3} rad; oscillator {:.4} Hz, amplitude {:.3} rad\n",
            mt.frequency_hz, mt.amplitude_rad, mt.reference_frequency_hz, mt.reference_amplitude_rad
        );
    }
    if let Some(re) = &r.reedman {
        s += &reedman::render(re);
    }
    s
}

/// `armloop reproduce`: runs, prints the table, returns the exit code.
pub fn command(which: Which, out: Option<PathBuf>, hil: bool) -> ExitCode {
    let out = out.unwrap_or_else(|| {
        PathBuf::from("runs").join(format!("reproduce-{}", crate::run_dir::utc_timestamp()))
    });
    match reproduce(which, &out, hil) {
        Ok(r) => {
            print!("{}", render(&r, &out.display().to_string()));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("armloop: error: {e}");
            ExitCode::from(2)
        }
    }
}
