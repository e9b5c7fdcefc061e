//! What the driver loop reports when it ends: counts, timing percentiles, events, rt set-up.

use crate::counts::DriverCounts;
use armloop_rt::{EventRecord, Percentiles, RtReport};
use serde::{Deserialize, Serialize};

/// The driver side of a run (goes into `plant-report.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DriverReport {
    /// The loop's counters (flat fields of the report: `ticks`, `braked_ticks`, ...).
    #[serde(flatten)]
    pub counts: DriverCounts,
    /// Tick wake-up latency (µs).
    pub tick_latency_us: Percentiles,
    /// Round trip: command received − sample time of the sensor frame it echoes (µs).
    pub round_trip_us: Percentiles,
    /// Real-time set-up obtained.
    pub rt: RtReport,
    /// System-heap allocations on the loop thread while it ran (must be 0); `None` where the
    /// counting allocator is not the process's global allocator (nothing was counted).
    #[serde(default)]
    pub allocations_in_loop: Option<u64>,
    /// Allocations the loop took from the preallocated pool (iceoryx2's per-sample state).
    #[serde(default)]
    pub pool_allocations_in_loop: Option<u64>,
    /// Of `allocations_in_loop`, those iceoryx2's sensor-event notifier made while rebuilding
    /// its listener table because a listener attached or left (sensor trigger: the controller
    /// started or stopped). Bounded by the number of such changes, never per tick.
    #[serde(default)]
    pub allocations_on_listener_change: Option<u64>,
    /// Safety events (command_stale, invalid_command, rearmed).
    pub events: Vec<EventRecord>,
    /// Events that did not fit the preallocated log.
    pub events_dropped: u64,
    /// How the loop ended: "terminated" (signal), "max_ticks", "hardware_error" (a fatal
    /// hardware error: the loop returns `DriverError::HardwareFault` holding this report).
    pub end_reason: String,
    /// "timer" (the controller's own timer releases its cycles) or "sensor" (this loop's
    /// sensor frames wake the controller and the loop waits for its command).
    #[serde(default)]
    pub trigger: String,
    /// The command timeout this run used (ns): no fresh command for this long brakes.
    #[serde(default)]
    pub command_timeout_ns: u64,
}
