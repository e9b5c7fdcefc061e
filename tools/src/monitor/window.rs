//! Latency percentiles the monitor builds itself from telemetry frames: one histogram since the
//! monitor started and a sliding one over the last second (ten 100 ms slots by the frames'
//! release times, so a monitor that was descheduled still files each frame where it belongs).

use hdrhistogram::Histogram;

/// Length of one slot of the sliding window (ns).
pub const SLOT_NS: u64 = 100_000_000;
/// Slots in the window: 10 × 100 ms = the last second (the newest slot still filling).
pub const SLOTS: usize = 10;
/// Largest latency a histogram holds (ns); larger values are filed as this (10 s).
const MAX_NS: u64 = 10_000_000_000;
/// Two significant digits: 1 % resolution, ~18 KiB per histogram.
const SIGFIG: u8 = 2;

/// Percentiles of one histogram, in µs; `count` 0 means no samples (every value is then 0).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Percentiles {
    pub count: u64,
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

fn histogram() -> Histogram<u64> {
    // The bounds are constants that hdrhistogram accepts (1 ≤ low, high ≥ 2 low, sigfig ≤ 5).
    Histogram::new_with_bounds(1, MAX_NS, SIGFIG).unwrap_or_else(|_| unreachable_bounds())
}

#[cold]
fn unreachable_bounds() -> Histogram<u64> {
    // Only reached if the constants above were edited into something hdrhistogram refuses.
    Histogram::new(SIGFIG).unwrap_or_else(|_| std::process::abort())
}

fn percentiles(h: &Histogram<u64>) -> Percentiles {
    if h.is_empty() {
        return Percentiles::default();
    }
    let us = |ns: u64| ns as f64 / 1000.0;
    Percentiles {
        count: h.len(),
        p50: us(h.value_at_quantile(0.50)),
        p99: us(h.value_at_quantile(0.99)),
        p999: us(h.value_at_quantile(0.999)),
        max: us(h.max()),
    }
}

/// One latency measure (wake-up or execution): since start and over the last second.
#[derive(Debug, Clone)]
pub struct LatencyWindow {
    since_start: Histogram<u64>,
    /// `(slot id, histogram)`; slot id = release_ns / SLOT_NS; ring index = id % SLOTS.
    slots: Vec<(u64, Histogram<u64>)>,
    newest_slot: u64,
    merged: Histogram<u64>,
}

impl Default for LatencyWindow {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyWindow {
    /// An empty window.
    pub fn new() -> Self {
        Self {
            since_start: histogram(),
            slots: (0..SLOTS).map(|_| (u64::MAX, histogram())).collect(),
            newest_slot: 0,
            merged: histogram(),
        }
    }

    /// Files one cycle's `value_ns` under its release time.
    pub fn record(&mut self, release_ns: u64, value_ns: u64) {
        let v = value_ns.clamp(1, MAX_NS);
        self.since_start.saturating_record(v);
        let id = release_ns / SLOT_NS;
        // A frame older than the window (it arrived very late) counts since start only.
        if id + (SLOTS as u64) <= self.newest_slot {
            return;
        }
        self.newest_slot = self.newest_slot.max(id);
        let (slot_id, h) = &mut self.slots[(id % SLOTS as u64) as usize];
        if *slot_id != id {
            h.reset();
            *slot_id = id;
        }
        h.saturating_record(v);
    }

    /// Percentiles since the monitor started.
    pub fn since_start(&self) -> Percentiles {
        percentiles(&self.since_start)
    }

    /// Percentiles over the slots of the last second (by the newest frame's release time).
    pub fn last_second(&mut self) -> Percentiles {
        self.merged.reset();
        let oldest = self.newest_slot.saturating_sub(SLOTS as u64 - 1);
        for (id, h) in &self.slots {
            if *id != u64::MAX && *id >= oldest && *id <= self.newest_slot {
                // Same bounds and precision: adding cannot fail.
                let _ = self.merged.add(h);
            }
        }
        percentiles(&self.merged)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn the_window_forgets_what_is_older_than_a_second_and_the_total_does_not() {
        let mut w = LatencyWindow::new();
        // The first second: 1000 cycles of 500 µs.
        for k in 0..1000 {
            w.record(k * MS, 500_000);
        }
        // The next 1.2 s: 20 µs.
        for k in 1000..2200 {
            w.record(k * MS, 20_000);
        }
        let last = w.last_second();
        assert!((last.max - 20.0).abs() < 0.5, "{last:?}");
        assert!(last.count >= 900 && last.count <= 1000, "{last:?}");
        let all = w.since_start();
        assert_eq!(all.count, 2200);
        assert!((all.max - 500.0).abs() < 5.0, "{all:?}");
        assert!((all.p50 - 20.0).abs() < 0.5, "{all:?}");
    }

    #[test]
    fn percentiles_are_those_of_the_samples() {
        let mut w = LatencyWindow::new();
        // 1..=1000 µs, one each, within one second.
        for k in 1..=1000u64 {
            w.record(k * 100_000, k * 1000);
        }
        let p = w.last_second();
        assert_eq!(p.count, 1000);
        assert!((p.p50 - 500.0).abs() <= 5.0, "{p:?}");
        assert!((p.p99 - 990.0).abs() <= 10.0, "{p:?}");
        assert!((p.max - 1000.0).abs() <= 10.0, "{p:?}");
    }

    #[test]
    fn a_late_frame_older_than_the_window_counts_since_start_only() {
        let mut w = LatencyWindow::new();
        w.record(5_000 * MS, 10_000);
        w.record(100 * MS, 900_000);
        assert_eq!(w.last_second().count, 1);
        assert_eq!(w.since_start().count, 2);
        assert_eq!(LatencyWindow::new().last_second(), Percentiles::default());
    }
}
