//! Typed errors of the real-time plumbing.

use thiserror::Error;

/// What went wrong while setting up the process or reading the clock.
#[derive(Debug, Error)]
pub enum RtError {
    /// A period of zero cannot be ticked.
    #[error("RtError::ZeroPeriod: a period of 0 ns cannot be ticked; use 100000..=10000000 ns")]
    ZeroPeriod,
    /// A helper thread could not be started.
    #[error("RtError::Thread: cannot start a helper thread: {0}")]
    Thread(std::io::Error),
    /// The termination signal handlers could not be installed.
    #[error("RtError::Signals: cannot install SIGINT/SIGTERM handlers: {0}")]
    Signals(std::io::Error),
    /// A histogram could not be allocated.
    #[error("RtError::Histogram: cannot allocate a timing histogram: {0}")]
    Histogram(String),
    /// An interval log (`.hlog`) could not be written or read.
    #[error("RtError::IntervalLog: {file}: {reason}")]
    IntervalLog { file: String, reason: String },
    /// A run-folder output (a rotated stream, a report) could not be written.
    #[error("RtError::Output: {file}: {reason}")]
    Output { file: String, reason: String },
}
