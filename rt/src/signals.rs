//! SIGINT/SIGTERM as a flag the loops poll once per cycle (no work in the handler).

use crate::error::RtError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Set once SIGINT or SIGTERM arrived.
#[derive(Debug, Clone)]
pub struct TerminationFlag(Arc<AtomicBool>);

impl TerminationFlag {
    /// True once a termination signal arrived (or [`TerminationFlag::raise`] was called).
    pub fn is_raised(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
    /// Raises the flag from inside the process (e.g. a writer thread that failed).
    pub fn raise(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
    /// A flag that no signal raises (tests, offline runs).
    pub fn detached() -> Self {
        Self(Arc::new(AtomicBool::new(false)))
    }
}

/// Installs handlers for SIGINT and SIGTERM that raise the returned flag.
pub fn install_termination_flag() -> Result<TerminationFlag, RtError> {
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&flag)).map_err(RtError::Signals)?;
    }
    Ok(TerminationFlag(flag))
}
