//! `controller-report.json`: what one controller run did, measured.

use crate::timing::TimingSummary;
use crate::tracking::TrackingSummary;
use armloop_rt::{EventRecord, HostFacts, RtReport};
use serde::{Deserialize, Serialize};

/// Channel counts seen by the controller.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IpcSummary {
    /// New sensor frames used.
    pub sensor_frames: u64,
    /// Commands published.
    pub command_frames: u64,
    /// Gaps in the sensor sequence numbers.
    pub sensor_frames_lost: u64,
    /// Gaps in the command sequence numbers, as the plant reported them.
    pub command_frames_lost: u64,
    /// Sensor frames rejected by validation.
    pub invalid_frames: u64,
    /// Cycles that ran on a frame already used (no new one had arrived).
    pub held_cycles: u64,
    /// Frames with a new sequence number whose sample was too old to use (a stuck sensor
    /// path: `MAX_SAMPLE_AGE_PERIODS`), or not after the last one used.
    #[serde(default)]
    pub old_samples: u64,
    /// Telemetry rows written to telemetry.csv.
    pub telemetry_rows: u64,
    /// Telemetry frames that found the ring full (lost).
    pub telemetry_dropped: u64,
}

/// Real-time facts of the run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RtSummary {
    #[serde(flatten)]
    pub obtained: RtReport,
    /// System-heap allocations made by the loop thread after start-up (must be 0).
    pub allocations_in_loop: u64,
    /// iceoryx2's per-sample allocations served by the preallocated real-time pool.
    pub pool_allocations_in_loop: u64,
    /// Most pool blocks in use at once.
    pub pool_high_water: u64,
    /// The loop thread's CPU time over the loop's wall time (fraction of one core); absent
    /// from reports written before it was measured, and 0 in a service-mode live report.
    #[serde(default)]
    pub loop_cpu_share: f64,
    /// How the loop waited for its releases: "sleep", or "sleep_spin <µs> us".
    #[serde(default)]
    pub wake: String,
    pub host: HostFacts,
}

/// Safety part.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SafetySummary {
    pub events: Vec<EventRecord>,
    pub events_dropped: u64,
    /// Service mode: the oldest events, already published and written to `events.jsonl`, that
    /// the in-memory log forgot to keep recording (not in `events`).
    #[serde(default)]
    pub events_forgotten: u64,
    /// The latched fault, if the run ended on one.
    pub fault: Option<String>,
    /// Cycles without a new sensor frame that latch `sensor_stale` in this run (the
    /// scenario's value, or the 100 ms default at its rate).
    #[serde(default)]
    pub sensor_stale_cycles: u32,
}

/// The whole controller report.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ControllerReport {
    pub source: String,
    /// This process's id (the launcher checks that controller and plant are separate processes).
    pub pid: u32,
    pub scenario: String,
    pub law: String,
    pub velocity_estimator: String,
    pub period_us: u64,
    pub cycles: u64,
    pub duration_s: f64,
    /// "completed", "terminated" (signal), "fault".
    pub end_reason: String,
    pub tracking: TrackingSummary,
    pub timing: TimingSummary,
    pub ipc: IpcSummary,
    pub rt: RtSummary,
    pub safety: SafetySummary,
    /// Version, commit, scenario hash, start (README, "The run folder"); absent from reports
    /// of earlier versions and of the offline simulator.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<armloop_rt::Provenance>,
}

/// When this process started: the first call's time (the daemon's `main` calls it first).
pub fn process_started() -> std::time::SystemTime {
    static STARTED: std::sync::OnceLock<std::time::SystemTime> = std::sync::OnceLock::new();
    *STARTED.get_or_init(std::time::SystemTime::now)
}

/// The provenance of this process for the scenario `file` (a path, or `builtin:<name>`): the
/// bytes hashed are the file's as read now, or the built-in text.
pub fn provenance_of(file: &str) -> armloop_rt::Provenance {
    let bytes = match file.strip_prefix("builtin:") {
        Some(name) => scenarios::builtin_scenario(name)
            .unwrap_or_default()
            .as_bytes()
            .to_vec(),
        None => std::fs::read(file).unwrap_or_default(),
    };
    armloop_rt::Provenance::new(&bytes, process_started())
}
