//! The controller's timing figures (DESIGN.md definitions) in preallocated HdrHistograms.

use armloop_rt::{LatencyHistogram, Percentiles, Release, RtError};
use serde::{Deserialize, Serialize};

/// Timing of every cycle; recording allocates nothing.
#[derive(Debug, Clone)]
pub struct ControllerTiming {
    /// Thread resumed − release.
    pub wakeup: LatencyHistogram,
    /// Command published − wake-up.
    pub execution: LatencyHistogram,
    /// Command published − sample time of the sensor frame used (fresh frames only).
    pub sensor_to_command: LatencyHistogram,
    /// Plant-side round trip as the plant reports it (each new report once).
    pub round_trip: LatencyHistogram,
    /// Sensor frame read − its sample time (fresh frames only).
    pub sensor_age: LatencyHistogram,
    /// Commands published later than release + budget.
    pub deadline_misses: u64,
    budget_ns: u64,
    last_round_trip_ns: u64,
}

/// The timing part of a report.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TimingSummary {
    pub wakeup_latency_us: Percentiles,
    pub execution_us: Percentiles,
    pub sensor_to_command_us: Percentiles,
    pub round_trip_us: Percentiles,
    pub sensor_age_us: Percentiles,
    pub deadline_budget_us: f64,
    pub deadline_misses: u64,
    pub skipped_releases: u64,
    /// What released the cycles: "timer" (own schedule) or "sensor" (each sensor frame).
    #[serde(default)]
    pub trigger: String,
}

impl ControllerTiming {
    /// Empty histograms; a command later than release + `budget_ns` is a deadline miss.
    pub fn new(budget_ns: u64) -> Result<Self, RtError> {
        Ok(Self {
            wakeup: LatencyHistogram::new()?,
            execution: LatencyHistogram::new()?,
            sensor_to_command: LatencyHistogram::new()?,
            round_trip: LatencyHistogram::new()?,
            sensor_age: LatencyHistogram::new()?,
            deadline_misses: 0,
            budget_ns,
            last_round_trip_ns: 0,
        })
    }

    /// Records one cycle. Returns true if it missed its deadline.
    pub fn record_cycle(&mut self, release: &Release, published_ns: u64) -> bool {
        self.wakeup.record_ns(release.wakeup_latency_ns());
        self.execution
            .record_ns(published_ns.saturating_sub(release.woke_ns));
        let missed = published_ns > release.release_ns + self.budget_ns;
        if missed {
            self.deadline_misses += 1;
        }
        missed
    }

    /// Records the latencies of a fresh sensor frame.
    pub fn record_sensor(
        &mut self,
        sample_ns: u64,
        read_ns: u64,
        published_ns: u64,
        round_trip_ns: u64,
    ) {
        self.sensor_age.record_ns(read_ns.saturating_sub(sample_ns));
        self.sensor_to_command
            .record_ns(published_ns.saturating_sub(sample_ns));
        if round_trip_ns != 0 && round_trip_ns != self.last_round_trip_ns {
            self.round_trip.record_ns(round_trip_ns);
            self.last_round_trip_ns = round_trip_ns;
        }
    }

    /// The report form.
    pub fn summary(&self, skipped_releases: u64) -> TimingSummary {
        TimingSummary {
            wakeup_latency_us: self.wakeup.percentiles_us(),
            execution_us: self.execution.percentiles_us(),
            sensor_to_command_us: self.sensor_to_command.percentiles_us(),
            round_trip_us: self.round_trip.percentiles_us(),
            sensor_age_us: self.sensor_age.percentiles_us(),
            deadline_budget_us: self.budget_ns as f64 / 1_000.0,
            deadline_misses: self.deadline_misses,
            skipped_releases,
            trigger: "timer".to_string(),
        }
    }
}
