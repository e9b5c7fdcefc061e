//! Service mode's periodic `controller-report.json`, built on the telemetry writer thread from
//! the frames it already drains (cycles, tracking, wake-up / execution / sensor-to-command /
//! round-trip percentiles, deadline misses, skipped releases), the process's real-time
//! allocation counter (an atomic), and what the set-up knew before the loop started. It is
//! written atomically (temporary file, rename) every `[output] report_interval_s`; the loop
//! does nothing for it.
//!
//! What only the loop knows until it ends is the report at exit's: the events (live in
//! `events.jsonl`), the latched fault, the watchdog's frame counts and the sensor age. The
//! periodic report says `end_reason = "running"`.

use crate::report::ControllerReport;
use crate::timing::TimingSummary;
use crate::tracking::TrackingStats;
use armloop_rt::{LatencyHistogram, RtError};
use ipc_types::TelemetryFrame;
use std::path::{Path, PathBuf};

/// The report file's name.
pub const REPORT_FILE: &str = "controller-report.json";

/// What the set-up hands the writer before the loop starts.
#[derive(Debug, Clone)]
pub struct LiveStatic {
    /// The report's fixed parts (scenario, law, rt set-up, host, provenance); counts are 0.
    pub template: ControllerReport,
    /// A command later than release + this is a deadline miss (ns).
    pub budget_ns: u64,
    /// The process's real-time heap and pool counts when the loop started.
    pub heap_before: u64,
    pub pool_before: u64,
}

/// The periodic report's state on the writer thread.
pub struct LiveReport {
    path: PathBuf,
    every_ns: u64,
    next_ns: u64,
    statics: Option<LiveStatic>,
    wakeup: LatencyHistogram,
    execution: LatencyHistogram,
    sensor_to_command: LatencyHistogram,
    round_trip: LatencyHistogram,
    last_round_trip_ns: u64,
    misses: u64,
    skipped: u64,
    last_cycle: Option<u64>,
    sensor_frames: u64,
    command_sequence: u64,
    last_t_s: f64,
}

impl LiveReport {
    /// A report into `dir`, every `every_ns`.
    pub fn new(dir: &Path, every_ns: u64) -> Result<Self, RtError> {
        Ok(Self {
            path: dir.join(REPORT_FILE),
            every_ns,
            next_ns: 0,
            statics: None,
            wakeup: LatencyHistogram::new()?,
            execution: LatencyHistogram::new()?,
            sensor_to_command: LatencyHistogram::new()?,
            round_trip: LatencyHistogram::new()?,
            last_round_trip_ns: 0,
            misses: 0,
            skipped: 0,
            last_cycle: None,
            sensor_frames: 0,
            command_sequence: 0,
            last_t_s: 0.0,
        })
    }

    /// The loop is set up: reports may start.
    pub fn begin(&mut self, st: LiveStatic) {
        self.statics = Some(st);
    }

    /// Counts one frame (`fresh`: it used a new sensor frame), as the loop's own timing does.
    pub fn add(&mut self, f: &TelemetryFrame, fresh: bool) {
        self.wakeup.record_ns(f.wakeup_latency_ns);
        self.execution.record_ns(f.execution_ns);
        let budget = self.statics.as_ref().map_or(u64::MAX, |s| s.budget_ns);
        if f.header.publish_time_ns > f.release_ns.saturating_add(budget) {
            self.misses += 1;
        }
        if let Some(last) = self.last_cycle {
            self.skipped += f.cycle.saturating_sub(last + 1);
        }
        self.last_cycle = Some(f.cycle);
        if fresh {
            self.sensor_frames += 1;
            self.sensor_to_command.record_ns(f.sensor_to_command_ns);
            if f.round_trip_ns != 0 && f.round_trip_ns != self.last_round_trip_ns {
                self.round_trip.record_ns(f.round_trip_ns);
                self.last_round_trip_ns = f.round_trip_ns;
            }
        }
        self.command_sequence = f.header.sequence;
        self.last_t_s = f.t_s;
    }

    /// Writes the report if its interval passed (never before [`LiveReport::begin`]).
    pub fn maybe_write(&mut self, now_ns: u64, rows: u64, tracking: &TrackingStats) {
        if self.statics.is_none() {
            return;
        }
        if self.next_ns == 0 {
            self.next_ns = now_ns + self.every_ns;
            return;
        }
        if now_ns < self.next_ns {
            return;
        }
        self.next_ns = now_ns + self.every_ns;
        if let Some(report) = self.snapshot(rows, tracking) {
            if let Err(e) = armloop_rt::write_json_atomic(&self.path, &report) {
                eprintln!("controller: warning: {e}");
            }
        }
    }

    /// The report as of the frames drained so far.
    pub fn snapshot(&self, rows: u64, tracking: &TrackingStats) -> Option<ControllerReport> {
        let st = self.statics.as_ref()?;
        let mut r = st.template.clone();
        let now = armloop_rt::alloc_guard::rt_alloc_stats();
        r.cycles = rows;
        r.duration_s = self.last_t_s;
        r.end_reason = "running".to_string();
        r.tracking = tracking.summary();
        r.timing = TimingSummary {
            wakeup_latency_us: self.wakeup.percentiles_us(),
            execution_us: self.execution.percentiles_us(),
            sensor_to_command_us: self.sensor_to_command.percentiles_us(),
            round_trip_us: self.round_trip.percentiles_us(),
            deadline_misses: self.misses,
            skipped_releases: self.skipped,
            ..st.template.timing.clone()
        };
        r.ipc.sensor_frames = self.sensor_frames;
        r.ipc.command_frames = self.command_sequence;
        r.ipc.telemetry_rows = rows;
        r.rt.allocations_in_loop = now.heap.saturating_sub(st.heap_before);
        r.rt.pool_allocations_in_loop = now.pool.saturating_sub(st.pool_before);
        r.rt.pool_high_water = now.pool_high_water;
        Some(r)
    }
}
