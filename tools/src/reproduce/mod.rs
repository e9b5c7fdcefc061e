//! `armloop reproduce`: the experiments of papers 002 and 001 on the emulated rig.

use std::path::PathBuf;
use std::process::ExitCode;

/// Which paper's experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    Microbox,
    Suresh,
    All,
}

/// Runs the experiments; returns the exit code.
pub fn command(_which: Which, _out: Option<PathBuf>, _hil: bool) -> ExitCode {
    ExitCode::from(2)
}
