//! The driver loop's counters, declared once: [`DriverCounts`], the plain values the reports
//! carry (flattened into [`crate::report::DriverReport`]), and [`LiveCounters`], their
//! relaxed-atomic twin through which the real-time loop hands them to the periodic report's
//! writer thread (wait-free: no lock, no allocation).

use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};

/// Declares both structs from one field list, so a counter added to the report cannot be
/// missing from the periodic report, or the other way round.
macro_rules! driver_counters {
    ($( $(#[$doc:meta])* $name:ident ),* $(,)?) => {
        /// The driver loop's counters (report fields, at the top level of `driver`).
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
        pub struct DriverCounts {
            $( $(#[$doc])* #[serde(default)] pub $name: u64, )*
        }

        /// [`DriverCounts`] as relaxed atomics: the loop stores, the writer thread loads.
        #[derive(Debug, Default)]
        pub struct LiveCounters {
            $( pub $name: AtomicU64, )*
        }

        impl LiveCounters {
            /// Stores `c` (loop side: relaxed stores only).
            pub fn store(&self, c: &DriverCounts) {
                $( self.$name.store(c.$name, Ordering::Relaxed); )*
            }

            /// The counters as last stored.
            pub fn load(&self) -> DriverCounts {
                DriverCounts { $( $name: self.$name.load(Ordering::Relaxed), )* }
            }
        }
    };
}

driver_counters! {
    /// Ticks run.
    ticks,
    /// Releases skipped because they had passed.
    skipped_releases,
    /// Sensor frames published.
    sensor_frames,
    /// Valid fresh commands received.
    command_frames,
    /// Invalid commands rejected.
    invalid_commands,
    /// Gaps in the command sequence numbers.
    command_frames_lost,
    /// Ticks spent braked after the first command arrived.
    braked_ticks,
    /// Ticks whose read found no new sample (no sensor frame published).
    no_sample_ticks,
    /// Transient hardware errors (counted; the drive went on).
    hardware_transient_errors,
    /// Commands refused because the hardware does not accept their mode (braked).
    refused_mode_commands,
    /// Commands dropped because iceoryx2 says their publisher is not the controller's port.
    commands_from_others,
    /// Valid commands not applied because they answered a sensor sample older than the
    /// command timeout (a stuck sensor path on the controller's side).
    old_sample_commands,
    /// Ticks whose actuation the drive's own limits clamped (the controller asked for more
    /// than the drive's rating).
    clamped_ticks,
    /// Tick samples that found the interval-log ring full (missing from the `.hlog` files).
    timing_log_dropped,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_the_loop_stores_the_writer_loads() {
        let live = LiveCounters::default();
        let c = DriverCounts {
            ticks: 7,
            timing_log_dropped: 3,
            clamped_ticks: 2,
            ..DriverCounts::default()
        };
        live.store(&c);
        assert_eq!(live.load(), c);
    }

    #[test]
    fn the_counters_are_flat_report_fields_and_old_reports_still_read() {
        let json = serde_json::to_value(DriverCounts::default()).unwrap();
        assert_eq!(json["braked_ticks"], 0);
        let old: DriverCounts = serde_json::from_str(r#"{"ticks": 5}"#).unwrap();
        assert_eq!((old.ticks, old.no_sample_ticks), (5, 0));
    }
}
