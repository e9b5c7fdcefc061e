//! Optional behaviour of the driver loop (issue 6): the trigger mode and the interval logs;
//! and who may inject faults (finding 12): the backend kinds and the one refusal rule.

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
    /// Rollover of those logs (default: one file each).
    pub hlog_rotation: armloop_rt::RotationPolicy,
    /// Service mode: the daemon's report, rewritten periodically while the loop runs (needs
    /// `hlog_dir`: the timing-log thread writes it).
    pub live_report: Option<crate::live_report::LiveReport>,
}

/// What a [`crate::Hardware`] backend drives (finding 12): fault injection, which makes a
/// plant lie or panic on purpose, is for emulated arms only. The kind is a property of the
/// backend type ([`crate::Hardware::backend_kind`]), whose default is [`BackendKind::Real`]:
/// a backend that does not declare itself emulated is treated as real, so forgetting the
/// declaration refuses injection instead of allowing it against an arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendKind {
    /// A model of an arm in software (the plant emulator's plants).
    Emulated,
    /// Anything else: a drive, a bus, a mock standing in for one.
    Real,
}

/// Fault-injection flags given to a driver whose backend is not emulated.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("fault injection ({flags}) refused: the backend drives a real arm; injection is for the emulator only")]
pub struct InjectionRefused {
    /// The flags, as the command line names them.
    pub flags: String,
}

/// Refuses the injection `flags` (command-line names; empty: nothing injected) unless `kind`
/// is [`BackendKind::Emulated`]. Every driver binary calls this before it wraps a backend.
pub fn allow_injection(kind: BackendKind, flags: &[&str]) -> Result<(), InjectionRefused> {
    if flags.is_empty() || kind == BackendKind::Emulated {
        Ok(())
    } else {
        Err(InjectionRefused {
            flags: flags.join(", "),
        })
    }
}
