//! The figures of `armloop bench`: one row per measured quantity, medians over the runs, and
//! the ratios and absolute figures held against the project's timing targets (README "What to
//! expect"), each target defined once below.

use super::{BenchRun, Ratio, Row};
use armloop_rt::Percentiles;

/// A bound a figure is held to: `value <= bound` (inclusive) or `value < bound`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    pub bound: f64,
    pub inclusive: bool,
}

impl Target {
    const fn at_most(bound: f64) -> Self {
        Self {
            bound,
            inclusive: true,
        }
    }
    const fn below(bound: f64) -> Self {
        Self {
            bound,
            inclusive: false,
        }
    }
    /// Whether `value` meets the target (NaN never does).
    pub fn met(self, value: f64) -> bool {
        if self.inclusive {
            value <= self.bound
        } else {
            value < self.bound
        }
    }
    /// "≤ 1.2", "< 0.5 %", "< 50 µs": the target as `bench.json` and the table print it.
    pub fn describe(self, unit: &str) -> String {
        let op = if self.inclusive { "≤" } else { "<" };
        match unit {
            "×" => format!("{op} {}", self.bound),
            _ => format!("{op} {} {unit}", self.bound),
        }
    }
}

/// Timer-mode controller wake-up p99 against the bare loop's in the same run (issue 15): armloop
/// may add at most 10 % to what the host gives a periodic FIFO thread doing nothing else.
pub const WAKEUP_P99_TO_BARE: Target = Target::at_most(1.1);
/// Timer-mode controller wake-up p99 against cyclictest's: at most 20 % more.
pub const WAKEUP_P99_RATIO: Target = Target::at_most(1.2);
/// Sleep-then-spin wake-up p99 against cyclictest's (a sleeping loop): the spin must hide
/// most of the timer's lateness, not shave a little off it.
pub const SPIN_WAKEUP_P99_RATIO: Target = Target::at_most(0.5);
/// The sleep-then-spin loop's CPU share at 1 kHz, % of one core.
pub const SPIN_CPU_PERCENT_AT_1KHZ: Target = Target::at_most(10.0);
/// Timer-mode deadline misses, % of cycles.
pub const DEADLINE_MISS_PERCENT: Target = Target::below(0.5);
/// Timer-mode deadline misses (budget T/2) beyond the bare loop's own share of wake-ups later
/// than T/2 in the same run, percentage points (issue 15): what the host already loses is not
/// armloop's, anything more than 0.1 % of the cycles is.
pub const DEADLINE_MISS_OVER_BARE_POINTS: Target = Target::at_most(0.1);
/// Sensor-triggered round trip p99 against the raw iceoryx2 ping-pong's p99 in the same run
/// (issue 15): the controller's cycle between the two wake-ups may add at most 20 %.
pub const ROUND_TRIP_P99_RATIO: Target = Target::at_most(1.2);
/// Sensor-triggered round trip p50 against a raw iceoryx2 ping-pong's p50.
pub const ROUND_TRIP_P50_RATIO: Target = Target::at_most(2.0);
/// Sensor-triggered round trip p99 (µs).
pub const ROUND_TRIP_P99_US: Target = Target::below(50.0);
/// One cycle's execution p99, IPC included (µs).
pub const EXECUTION_P99_US: Target = Target::below(20.0);
/// One law step's p99 (µs).
pub const LAW_STEP_P99_US: Target = Target::below(2.0);

pub(super) fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn rows_of(run: &BenchRun) -> Vec<(String, String, Percentiles)> {
    let mut rows = vec![(
        "bare".to_string(),
        "(a) bare loop wake-up".to_string(),
        run.bare.wakeup_us,
    )];
    if let Some(c) = &run.cyclictest {
        rows.push((
            "cyclictest".to_string(),
            "(e) cyclictest wake-up".to_string(),
            c.wakeup_us,
        ));
    }
    rows.push((
        "pingpong".to_string(),
        "(b) iceoryx2 ping-pong, 2 cores".to_string(),
        run.pingpong.round_trip_us,
    ));
    rows.push((
        "pingpong_one_core".to_string(),
        "(b) iceoryx2 ping-pong, 1 core".to_string(),
        run.pingpong_one_core.round_trip_us,
    ));
    for (tag, r) in [
        ("timer", &run.timer),
        ("timer spin", &run.timer_spin),
        ("sensor", &run.sensor),
        ("sensor 1 core", &run.sensor_one_core),
    ] {
        let name = format!("(c) {tag}");
        rows.push((
            format!("{tag}.wakeup"),
            format!("{name}: wake-up"),
            r.wakeup_us,
        ));
        rows.push((
            format!("{tag}.execution"),
            format!("{name}: execution"),
            r.execution_us,
        ));
        rows.push((
            format!("{tag}.sensor_to_command"),
            format!("{name}: sensor→command"),
            r.sensor_to_command_us,
        ));
        rows.push((
            format!("{tag}.round_trip"),
            format!("{name}: round trip"),
            r.round_trip_us,
        ));
        if let Some(p) = r.plant_tick_latency_us {
            rows.push((
                format!("{tag}.plant_tick"),
                format!("{name}: plant tick"),
                p,
            ));
        }
    }
    for s in &run.steps {
        rows.push((
            format!("step.{}", s.what),
            format!("(d) {}", s.what),
            s.step_us,
        ));
    }
    rows
}

/// Medians of every figure over the runs (a figure missing from a run is left out of its median).
pub fn median_rows(runs: &[BenchRun]) -> Vec<Row> {
    let all: Vec<Vec<(String, String, Percentiles)>> = runs.iter().map(rows_of).collect();
    let Some(first) = all.first() else {
        return Vec::new();
    };
    first
        .iter()
        .map(|(key, label, _)| {
            let same: Vec<Percentiles> = all
                .iter()
                .filter_map(|rs| rs.iter().find(|(k, _, _)| k == key).map(|r| r.2))
                .collect();
            let m = |f: fn(&Percentiles) -> f64| median(same.iter().map(f).collect());
            Row {
                key: key.clone(),
                label: label.clone(),
                p50: m(|q| q.p50),
                p90: m(|q| q.p90),
                p99: m(|q| q.p99),
                p999: m(|q| q.p999),
                max: m(|q| q.max),
                count: median(same.iter().map(|q| q.count as f64).collect()) as u64,
            }
        })
        .collect()
}

fn ratio(label: &str, per_run: Vec<f64>, unit: &'static str, target: Target) -> Ratio {
    let m = median(per_run.clone());
    let finite = || per_run.iter().copied().filter(|v| v.is_finite());
    let (min, max) = if finite().next().is_some() {
        (
            finite().fold(f64::INFINITY, f64::min),
            finite().fold(f64::NEG_INFINITY, f64::max),
        )
    } else {
        (f64::NAN, f64::NAN)
    };
    Ratio {
        label: label.to_string(),
        median: m,
        min,
        max,
        per_run,
        unit,
        target: target.describe(unit),
        met: target.met(m),
    }
}

/// The ratios and targets, per run and as medians, for runs at `period_us`.
pub fn ratios(runs: &[BenchRun], period_us: u64) -> Vec<Ratio> {
    let per =
        |f: &dyn Fn(&BenchRun) -> Option<f64>| -> Vec<f64> { runs.iter().filter_map(f).collect() };
    let mut out = vec![ratio(
        "timer wake-up p99 / bare-loop p99",
        per(&|r| Some(r.timer.wakeup_us.p99 / r.bare.wakeup_us.p99)),
        "×",
        WAKEUP_P99_TO_BARE,
    )];
    let with_cyclictest = runs.iter().all(|r| r.cyclictest.is_some()) && !runs.is_empty();
    if with_cyclictest {
        out.push(ratio(
            "timer wake-up p99 / cyclictest p99",
            per(&|r| {
                r.cyclictest
                    .as_ref()
                    .map(|c| r.timer.wakeup_us.p99 / c.wakeup_us.p99)
            }),
            "×",
            WAKEUP_P99_RATIO,
        ));
    }
    // Sleep-then-spin: held to cyclictest, or to the bare loop (also sleeping) without it.
    out.push(if with_cyclictest {
        ratio(
            "timer sleep_spin wake-up p99 / cyclictest p99",
            per(&|r| {
                r.cyclictest
                    .as_ref()
                    .map(|c| r.timer_spin.wakeup_us.p99 / c.wakeup_us.p99)
            }),
            "×",
            SPIN_WAKEUP_P99_RATIO,
        )
    } else {
        ratio(
            "timer sleep_spin wake-up p99 / bare-loop p99",
            per(&|r| Some(r.timer_spin.wakeup_us.p99 / r.bare.wakeup_us.p99)),
            "×",
            SPIN_WAKEUP_P99_RATIO,
        )
    });
    // The 10 % budget is the 1 kHz one (the issue's); at other rates the share is printed
    // with each run (render) and kept in bench.json, not judged.
    if period_us == 1000 {
        out.push(ratio(
            "timer sleep_spin loop CPU",
            per(&|r| Some(100.0 * r.timer_spin.loop_cpu_share)),
            "%",
            SPIN_CPU_PERCENT_AT_1KHZ,
        ));
    }
    out.push(ratio(
        "timer deadline-miss rate",
        per(&|r| Some(100.0 * r.timer.deadline_misses as f64 / r.timer.cycles.max(1) as f64)),
        "%",
        DEADLINE_MISS_PERCENT,
    ));
    out.push(ratio(
        "timer deadline misses − bare loop later than T/2",
        per(&|r| {
            let misses = 100.0 * r.timer.deadline_misses as f64 / r.timer.cycles.max(1) as f64;
            Some(misses - r.bare.late_over_half_period_percent())
        }),
        "%",
        DEADLINE_MISS_OVER_BARE_POINTS,
    ));
    for (tag, one) in [("2 cores", false), ("1 core", true)] {
        let pick = move |r: &BenchRun| {
            if one {
                (
                    r.sensor_one_core.round_trip_us,
                    r.pingpong_one_core.round_trip_us,
                )
            } else {
                (r.sensor.round_trip_us, r.pingpong.round_trip_us)
            }
        };
        out.push(ratio(
            &format!("sensor round trip p50 / ping-pong p50, {tag}"),
            per(&|r| {
                let (a, b) = pick(r);
                Some(a.p50 / b.p50)
            }),
            "×",
            ROUND_TRIP_P50_RATIO,
        ));
        out.push(ratio(
            &format!("sensor round trip p99 / ping-pong p99, {tag}"),
            per(&|r| {
                let (a, b) = pick(r);
                Some(a.p99 / b.p99)
            }),
            "×",
            ROUND_TRIP_P99_RATIO,
        ));
        out.push(ratio(
            &format!("sensor round trip p99, {tag}"),
            per(&|r| Some(pick(r).0.p99)),
            "µs",
            ROUND_TRIP_P99_US,
        ));
    }
    out.push(ratio(
        "timer execution p99 (IPC included)",
        per(&|r| Some(r.timer.execution_us.p99)),
        "µs",
        EXECUTION_P99_US,
    ));
    out.push(ratio(
        "sensor execution p99 (IPC included), 2 cores",
        per(&|r| Some(r.sensor.execution_us.p99)),
        "µs",
        EXECUTION_P99_US,
    ));
    out.push(ratio(
        "sensor execution p99 (IPC included), 1 core",
        per(&|r| Some(r.sensor_one_core.execution_us.p99)),
        "µs",
        EXECUTION_P99_US,
    ));
    if let Some(first) = runs.first() {
        for s in first.steps.iter().filter(|s| s.what.starts_with("law ")) {
            out.push(ratio(
                &format!("{} step p99", s.what),
                per(&|r| {
                    r.steps
                        .iter()
                        .find(|x| x.what == s.what)
                        .map(|x| x.step_us.p99)
                }),
                "µs",
                LAW_STEP_P99_US,
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ratio_carries_its_median_and_spread() {
        let r = ratio("x", vec![1.3, 0.9, f64::NAN, 1.1], "×", WAKEUP_P99_RATIO);
        assert_eq!((r.median, r.min, r.max), (1.1, 0.9, 1.3));
        assert!(r.met && r.per_run.len() == 4);
        let none = ratio("y", vec![], "×", WAKEUP_P99_RATIO);
        assert!(none.median.is_nan() && none.min.is_nan() && !none.met);
    }

    #[test]
    fn medians_of_odd_and_even_counts() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(vec![]).is_nan());
    }

    #[test]
    fn targets_print_and_judge_as_the_readme_states_them() {
        assert_eq!(WAKEUP_P99_RATIO.describe("×"), "≤ 1.2");
        assert_eq!(WAKEUP_P99_TO_BARE.describe("×"), "≤ 1.1");
        assert_eq!(DEADLINE_MISS_OVER_BARE_POINTS.describe("%"), "≤ 0.1 %");
        assert!(ROUND_TRIP_P99_RATIO.met(1.2) && !ROUND_TRIP_P99_RATIO.met(1.21));
        assert_eq!(DEADLINE_MISS_PERCENT.describe("%"), "< 0.5 %");
        assert_eq!(ROUND_TRIP_P99_US.describe("µs"), "< 50 µs");
        assert!(WAKEUP_P99_RATIO.met(1.2) && !WAKEUP_P99_RATIO.met(1.21));
        assert!(!ROUND_TRIP_P99_US.met(50.0) && ROUND_TRIP_P99_US.met(49.9));
        assert!(!EXECUTION_P99_US.met(f64::NAN));
    }
}
