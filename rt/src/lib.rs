//! Real-time plumbing shared by both daemons: CLOCK_MONOTONIC, absolute-time sleeps, the
//! hard-periodic ticker with its skip policy, process set-up (SCHED_FIFO, mlockall, CPU
//! pinning, /dev/cpu_dma_latency), host facts, termination signals, preallocated timing
//! histograms and event logs, the counting allocator that proves a loop allocates nothing,
//! and systemd's READY/WATCHDOG notification (`notify`).
//!
//! This crate is not in DESIGN.md's table: both the controller and hw-driver need the same
//! clock and set-up, and neither may depend on the other, so it lives here once.

pub mod alloc_guard;
mod clock;
mod error;
mod events;
mod fault;
mod histogram;
mod hlog_read;
mod host;
mod housekeeping;
mod interval_log;
pub mod notify;
mod panic_guard;
mod peer_watch;
mod provenance;
mod recent_flags;
mod report_file;
pub mod rotation;
mod setup;
mod signals;
mod ticker;

pub use clock::{thread_cpu_ns, Clock, MonotonicClock, SimulatedClock, WakeClock};
pub use error::RtError;
pub use events::{Event, EventLog, EventRecord};
pub use fault::{DriveEvent, EventKind, EventSource, Fault, GuidanceEvent};
pub use histogram::{LatencyHistogram, Percentiles, MAX_TRACKABLE_NS};
pub use hlog_read::{read_hlog, HlogData, IntervalSummary};
pub use host::{kernel_preempt_model, HostFacts};
pub use housekeeping::{
    allowed_cpus, enter_housekeeping_cpus, housekeeping_cpus, MAX_HOUSEKEEPING_CPU,
};
pub use interval_log::{hlog_file_name, HlogOutput, IntervalRecorder, DEFAULT_INTERVAL_NS};
pub use panic_guard::{install_panic_guard, panic_message, panicked};
pub use peer_watch::PeerWatch;
pub use provenance::{civil_from_days, rfc3339_utc, sha256_hex, Provenance};
pub use recent_flags::{RecentFlags, RECENT_FLAGS_WINDOW};
pub use report_file::write_json_atomic;
pub use rotation::{RotatingFile, RotationPolicy};
pub use setup::{apply_rt_setup, RtGuard, RtReport, RtRequest};
pub use signals::{install_termination_flag, TerminationFlag};
pub use ticker::{Release, Ticker};

/// Nanoseconds per second.
pub const NS_PER_S: u64 = 1_000_000_000;
