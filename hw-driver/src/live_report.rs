//! The driver's report while it runs (service mode): the loop stores its counters into
//! relaxed atomics after each tick (wait-free: no lock, no allocation, no file), and the
//! timing-log thread, which already receives every tick's latency and round trip, builds a
//! [`DriverReport`] from those atomics and its own histograms every `every_ns` and hands it to
//! the daemon's writer (`plant-report.json`, `hw-driver-report.json`, atomically replaced).
//!
//! What the loop owns until it ends is not in the periodic report: its events (empty there;
//! the report at exit has them), and the plant's truth (the plant emulator's report at exit).

pub use crate::counts::LiveCounters;
use crate::report::DriverReport;
use armloop_rt::{LatencyHistogram, RtReport};
use std::sync::Arc;

/// What the writer thread needs besides the samples: set before the loop starts.
#[derive(Debug, Clone)]
pub struct LiveStatic {
    pub rt: RtReport,
    pub trigger: String,
    pub command_timeout_ns: u64,
    /// The process-wide real-time heap count when the loop started (the periodic report's
    /// `allocations_in_loop` counts from it).
    pub heap_before: u64,
    /// The same for pool allocations.
    pub pool_before: u64,
    /// False where the counting allocator is not installed (then the counts are `None`).
    pub counted: bool,
}

/// A daemon's periodic report: how often, and who writes the file.
#[derive(Clone)]
pub struct LiveReport {
    /// Interval between two reports (ns).
    pub every_ns: u64,
    /// Writes one report (the daemon wraps it in its own report and replaces the file).
    pub write: Arc<dyn Fn(&DriverReport) + Send + Sync>,
}

impl std::fmt::Debug for LiveReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveReport")
            .field("every_ns", &self.every_ns)
            .finish_non_exhaustive()
    }
}

/// The report as of now, from the atomics, the writer's histograms and the static facts.
pub fn snapshot(
    c: &LiveCounters,
    tick_latency: &LatencyHistogram,
    round_trip: &LatencyHistogram,
    st: &LiveStatic,
) -> DriverReport {
    let now = armloop_rt::alloc_guard::rt_alloc_stats();
    DriverReport {
        counts: c.load(),
        tick_latency_us: tick_latency.percentiles_us(),
        round_trip_us: round_trip.percentiles_us(),
        rt: st.rt.clone(),
        allocations_in_loop: st.counted.then(|| now.heap.saturating_sub(st.heap_before)),
        pool_allocations_in_loop: st.counted.then(|| now.pool.saturating_sub(st.pool_before)),
        allocations_on_listener_change: None,
        events: Vec::new(),
        events_dropped: 0,
        end_reason: "running".to_string(),
        trigger: st.trigger.clone(),
        command_timeout_ns: st.command_timeout_ns,
    }
}
