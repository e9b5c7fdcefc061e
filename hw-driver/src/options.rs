//! Optional behaviour of the driver loop (issue 6): the trigger mode and the interval logs.

/// What [`crate::run_driver_with`] does beyond [`crate::DriverConfig`]; the default is the
/// timer mode without interval logs (what [`crate::run_driver`] runs).
#[derive(Debug, Clone, Default)]
pub struct DriverOptions {
    /// Sensor-triggered mode: notify `hil/<arm>/sensor_event` after each sensor frame and wait
    /// (until release + `command_wait_ns`) for the controller's `command_event`, so the command
    /// computed from this tick's frame is applied in this tick.
    pub sensor_triggered: bool,
    /// How long after the release a tick waits for the command in sensor mode (ns); 0 = T/2.
    pub command_wait_ns: u64,
    /// Run folder for `plant_tick_latency.hlog` and `round_trip.hlog` (None: no logs).
    pub hlog_dir: Option<std::path::PathBuf>,
}
