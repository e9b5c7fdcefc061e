//! The figures of `armloop bench --arms N`, computed from plain samples: per arm and per
//! window (before and after a plant is killed), the controller's wake-up percentiles,
//! deadline misses, skipped releases, tracking RMS, frames lost and CPU share. No I/O here.

use armloop_rt::Percentiles;
use serde::Serialize;

/// One controller cycle as the bench received it from `hil/<arm>/telemetry`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Release time (CLOCK_MONOTONIC, ns).
    pub release_ns: u64,
    /// Wake-up latency (ns).
    pub wakeup_ns: u64,
    /// Command published (CLOCK_MONOTONIC, ns).
    pub published_ns: u64,
    /// Release index k.
    pub cycle: u64,
    /// The command's sequence number (one per cycle run).
    pub sequence: u64,
    /// True when the command was energized (ENABLE without BRAKE): the tracking counts then.
    pub energized: bool,
    /// Tip tracking error |x_ref − x| (m).
    pub error_m: f64,
}

/// One `hil/<arm>/status` frame, with the time the bench received it.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusSample {
    pub received_ns: u64,
    pub state: String,
    pub fault: String,
    pub deadline_misses: u64,
    pub frames_lost: u64,
}

/// What the bench reports for one arm over one window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WindowFigures {
    /// `whole run`, `before the kill`, `after the kill`.
    pub label: String,
    pub seconds: f64,
    /// Cycles received in the window.
    pub cycles: u64,
    pub wakeup_us: Percentiles,
    /// Commands published later than release + budget.
    pub deadline_misses: u64,
    /// Releases the loop skipped (index gaps not explained by telemetry the bench lost).
    pub skipped_releases: u64,
    /// Telemetry frames the bench's subscriber lost (its own loss, not the arm's).
    pub telemetry_lost: u64,
    /// Sensor frames the controller counted lost (its status frames at the window's ends).
    pub frames_lost: Option<u64>,
    /// RMS and max of the tip error over the energized cycles (mm).
    pub tracking_rms_mm: Option<f64>,
    pub tracking_max_mm: Option<f64>,
    /// utime + stime over the window, % of one CPU.
    pub controller_cpu_pct: Option<f64>,
    pub plant_cpu_pct: Option<f64>,
}

/// Percentiles (µs) of nanosecond values, nearest rank; all zero when empty.
pub fn percentiles_us(values_ns: &mut [u64]) -> Percentiles {
    if values_ns.is_empty() {
        return Percentiles::default();
    }
    values_ns.sort_unstable();
    let n = values_ns.len();
    let at = |q: f64| {
        // Nearest rank: the smallest value with at least q of the values at or below it.
        let rank = ((q * n as f64).ceil() as usize).clamp(1, n);
        values_ns[rank - 1] as f64 / 1_000.0
    };
    let sum: u128 = values_ns.iter().map(|&v| u128::from(v)).sum();
    Percentiles {
        count: n as u64,
        p50: at(0.50),
        p90: at(0.90),
        p99: at(0.99),
        p999: at(0.999),
        p9999: at(0.9999),
        max: values_ns[n - 1] as f64 / 1_000.0,
        mean: sum as f64 / n as f64 / 1_000.0,
    }
}

/// The timing and tracking figures of the samples released in `[from_ns, to_ns)`; `budget_ns`
/// is the scenario's deadline budget. The samples are in arrival order (the order of their
/// sequence numbers); gaps are judged between neighbours inside the window.
pub fn window(
    label: &str,
    samples: &[Sample],
    from_ns: u64,
    to_ns: u64,
    budget_ns: u64,
) -> WindowFigures {
    let inside: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.release_ns >= from_ns && s.release_ns < to_ns)
        .collect();
    let mut wakeups: Vec<u64> = inside.iter().map(|s| s.wakeup_ns).collect();
    let deadline_misses = inside
        .iter()
        .filter(|s| s.published_ns > s.release_ns + budget_ns)
        .count() as u64;
    let (mut skipped, mut lost) = (0u64, 0u64);
    for pair in inside.windows(2) {
        let dc = pair[1].cycle.saturating_sub(pair[0].cycle);
        let ds = pair[1].sequence.saturating_sub(pair[0].sequence);
        // Each cycle run has its own sequence number: a sequence gap is telemetry the bench
        // lost; the rest of a release-index gap is releases the loop skipped.
        lost += ds.saturating_sub(1);
        skipped += dc.saturating_sub(ds);
    }
    let errors: Vec<f64> = inside
        .iter()
        .filter(|s| s.energized)
        .map(|s| s.error_m)
        .collect();
    let (rms, max) = if errors.is_empty() {
        (None, None)
    } else {
        let ms = errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64;
        (
            Some(ms.sqrt() * 1e3),
            Some(errors.iter().cloned().fold(0.0, f64::max) * 1e3),
        )
    };
    WindowFigures {
        label: label.to_string(),
        seconds: to_ns.saturating_sub(from_ns) as f64 * 1e-9,
        cycles: inside.len() as u64,
        wakeup_us: percentiles_us(&mut wakeups),
        deadline_misses,
        skipped_releases: skipped,
        telemetry_lost: lost,
        frames_lost: None,
        tracking_rms_mm: rms,
        tracking_max_mm: max,
        controller_cpu_pct: None,
        plant_cpu_pct: None,
    }
}

/// The newest status received at or before `t_ns`.
pub fn status_at(statuses: &[StatusSample], t_ns: u64) -> Option<&StatusSample> {
    statuses.iter().rev().find(|s| s.received_ns <= t_ns)
}

/// The controller's count of lost sensor frames between two instants (its status frames).
pub fn frames_lost_between(statuses: &[StatusSample], from_ns: u64, to_ns: u64) -> Option<u64> {
    let a = status_at(statuses, from_ns)?;
    let b = status_at(statuses, to_ns)?;
    Some(b.frames_lost.saturating_sub(a.frames_lost))
}

/// CPU share (% of one CPU) of `ticks` clock ticks of utime + stime over `seconds`.
pub fn cpu_pct(ticks_from: u64, ticks_to: u64, ticks_per_s: u64, seconds: f64) -> Option<f64> {
    if seconds <= 0.0 || ticks_per_s == 0 || ticks_to < ticks_from {
        return None;
    }
    Some((ticks_to - ticks_from) as f64 / ticks_per_s as f64 / seconds * 100.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(k: u64, seq: u64, wakeup_us: u64, exec_us: u64, err_mm: f64) -> Sample {
        let release_ns = 1_000_000_000 + k * 1_000_000;
        Sample {
            release_ns,
            wakeup_ns: wakeup_us * 1_000,
            published_ns: release_ns + (wakeup_us + exec_us) * 1_000,
            cycle: k,
            sequence: seq,
            energized: true,
            error_m: err_mm * 1e-3,
        }
    }

    #[test]
    fn percentiles_use_the_nearest_rank() {
        let mut v: Vec<u64> = (1..=1000).map(|us| us * 1_000).collect();
        v.reverse();
        let p = percentiles_us(&mut v);
        assert_eq!(p.count, 1000);
        assert_eq!(p.p50, 500.0);
        assert_eq!(p.p99, 990.0);
        assert_eq!(p.p999, 999.0);
        assert_eq!(p.max, 1000.0);
        assert!((p.mean - 500.5).abs() < 1e-9);
        assert_eq!(percentiles_us(&mut []), Percentiles::default());
    }

    #[test]
    fn a_window_counts_misses_skips_and_its_own_losses_apart() {
        // k 0..10 run; release 5 skipped by the loop (sequence continues 5 → 6 at k 6);
        // telemetry of the cycle with sequence 8 lost by the bench (k 8).
        let mut s = Vec::new();
        let mut seq = 0;
        for k in 0..10u64 {
            if k == 5 {
                continue;
            }
            seq += 1;
            if k == 8 {
                continue;
            }
            // k 3 is late: 450 + 100 µs > 500 µs budget.
            let wake = if k == 3 { 450 } else { 20 };
            s.push(sample(k, seq, wake, 100, 1.0));
        }
        let w = window("all", &s, 0, u64::MAX, 500_000);
        assert_eq!(w.cycles, 8);
        assert_eq!(w.deadline_misses, 1);
        assert_eq!(w.skipped_releases, 1);
        assert_eq!(w.telemetry_lost, 1);
        assert_eq!(w.wakeup_us.max, 450.0);
        assert!((w.tracking_rms_mm.unwrap() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn windows_split_at_their_bounds_and_braked_cycles_do_not_track() {
        let mut s: Vec<Sample> = (0..10).map(|k| sample(k, k + 1, 20, 5, 3.0)).collect();
        for x in s.iter_mut().skip(5) {
            x.energized = false;
            x.error_m = 0.5; // a braked arm drifting from its reference
        }
        let t5 = s[5].release_ns;
        let before = window("before", &s, 0, t5, 500_000);
        let after = window("after", &s, t5, u64::MAX, 500_000);
        assert_eq!((before.cycles, after.cycles), (5, 5));
        assert!((before.tracking_rms_mm.unwrap() - 3.0).abs() < 1e-9);
        assert_eq!(after.tracking_rms_mm, None);
        assert!((before.seconds - 1.005).abs() < 1e-9, "{}", before.seconds);
    }

    #[test]
    fn tracking_rms_is_the_root_of_the_mean_square() {
        let s = vec![sample(0, 1, 10, 5, 3.0), sample(1, 2, 10, 5, 4.0)];
        let w = window("w", &s, 0, u64::MAX, 500_000);
        assert!((w.tracking_rms_mm.unwrap() - (12.5f64).sqrt()).abs() < 1e-9);
        assert!((w.tracking_max_mm.unwrap() - 4.0).abs() < 1e-9);
    }

    #[test]
    fn frames_lost_come_from_the_status_at_each_end() {
        let st = |t: u64, lost: u64| StatusSample {
            received_ns: t,
            state: "running".into(),
            fault: String::new(),
            deadline_misses: 0,
            frames_lost: lost,
        };
        let v = vec![st(100, 2), st(200, 5), st(300, 9)];
        assert_eq!(frames_lost_between(&v, 150, 350), Some(7));
        assert_eq!(frames_lost_between(&v, 50, 350), None);
        assert_eq!(status_at(&v, 250).map(|s| s.frames_lost), Some(5));
    }

    #[test]
    fn cpu_share_is_ticks_over_wall_time() {
        assert_eq!(cpu_pct(100, 150, 100, 10.0), Some(5.0));
        assert_eq!(cpu_pct(150, 100, 100, 10.0), None);
        assert_eq!(cpu_pct(0, 10, 100, 0.0), None);
    }
}
