//! The driver's report while it runs (service mode): the loop stores its counters into
//! relaxed atomics after each tick (wait-free: no lock, no allocation, no file), and the
//! timing-log thread, which already receives every tick's latency and round trip, builds a
//! [`DriverReport`] from those atomics and its own histograms every `every_ns` and hands it to
//! the daemon's writer (`plant-report.json`, `hw-driver-report.json`, atomically replaced).
//!
//! What the loop owns until it ends is not in the periodic report: its events (empty there;
//! the report at exit has them), and the plant's truth (the plant emulator's report at exit).

use crate::report::DriverReport;
use armloop_rt::{LatencyHistogram, RtReport};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// The loop's counters as the writer thread reads them.
#[derive(Debug, Default)]
pub struct LiveCounters {
    pub ticks: AtomicU64,
    pub skipped_releases: AtomicU64,
    pub sensor_frames: AtomicU64,
    pub command_frames: AtomicU64,
    pub invalid_commands: AtomicU64,
    pub command_frames_lost: AtomicU64,
    pub braked_ticks: AtomicU64,
    pub no_sample_ticks: AtomicU64,
    pub hardware_transient_errors: AtomicU64,
    pub refused_mode_commands: AtomicU64,
    pub commands_from_others: AtomicU64,
    pub old_sample_commands: AtomicU64,
    pub clamped_ticks: AtomicU64,
    pub timing_log_dropped: AtomicU64,
}

/// One tick's counters, as the loop hands them over.
#[derive(Debug, Clone, Copy, Default)]
pub struct TickCounts {
    pub ticks: u64,
    pub skipped_releases: u64,
    pub sensor_frames: u64,
    pub command_frames: u64,
    pub invalid_commands: u64,
    pub command_frames_lost: u64,
    pub braked_ticks: u64,
    pub no_sample_ticks: u64,
    pub hardware_transient_errors: u64,
    pub refused_mode_commands: u64,
    pub commands_from_others: u64,
    pub old_sample_commands: u64,
    pub clamped_ticks: u64,
    pub timing_log_dropped: u64,
}

impl LiveCounters {
    /// Stores `c` (loop side: relaxed stores only).
    pub fn store(&self, c: &TickCounts) {
        let s = |a: &AtomicU64, v: u64| a.store(v, Ordering::Relaxed);
        s(&self.ticks, c.ticks);
        s(&self.skipped_releases, c.skipped_releases);
        s(&self.sensor_frames, c.sensor_frames);
        s(&self.command_frames, c.command_frames);
        s(&self.invalid_commands, c.invalid_commands);
        s(&self.command_frames_lost, c.command_frames_lost);
        s(&self.braked_ticks, c.braked_ticks);
        s(&self.no_sample_ticks, c.no_sample_ticks);
        s(&self.hardware_transient_errors, c.hardware_transient_errors);
        s(&self.refused_mode_commands, c.refused_mode_commands);
        s(&self.commands_from_others, c.commands_from_others);
        s(&self.old_sample_commands, c.old_sample_commands);
        s(&self.clamped_ticks, c.clamped_ticks);
        s(&self.timing_log_dropped, c.timing_log_dropped);
    }
}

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
    let l = |a: &AtomicU64| a.load(Ordering::Relaxed);
    let now = armloop_rt::alloc_guard::rt_alloc_stats();
    DriverReport {
        ticks: l(&c.ticks),
        skipped_releases: l(&c.skipped_releases),
        sensor_frames: l(&c.sensor_frames),
        command_frames: l(&c.command_frames),
        invalid_commands: l(&c.invalid_commands),
        command_frames_lost: l(&c.command_frames_lost),
        braked_ticks: l(&c.braked_ticks),
        no_sample_ticks: l(&c.no_sample_ticks),
        hardware_transient_errors: l(&c.hardware_transient_errors),
        refused_mode_commands: l(&c.refused_mode_commands),
        commands_from_others: l(&c.commands_from_others),
        old_sample_commands: l(&c.old_sample_commands),
        clamped_ticks: l(&c.clamped_ticks),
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
        timing_log_dropped: l(&c.timing_log_dropped),
        command_timeout_ns: st.command_timeout_ns,
    }
}
