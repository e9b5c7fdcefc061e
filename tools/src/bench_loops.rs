//! The in-process measurements of `armloop bench`: (a) a bare `clock_nanosleep` loop with the
//! controller's real-time set-up (what cyclictest measures), and (d) the duration of one step of
//! every control law and of one whole controller cycle without IPC, each timed one by one so
//! that percentiles (not only a mean) come out.

use crate::error::ToolError;
use armloop_rt::{
    apply_rt_setup, Clock, EventLog, LatencyHistogram, MonotonicClock, Percentiles, RtReport,
    RtRequest, TerminationFlag, Ticker,
};
use controller::laws::{registry, LawContext};
use controller::trajectory::Trajectory;
use controller::ControllerCycle;
use hw_driver::{Actuation, Hardware};
use ipc_types::{CommandMode, SensorFrame};
use scenarios::Scenario;

/// What the bare loop measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BareRun {
    /// Thread resumed − release (µs).
    pub wakeup_us: Percentiles,
    pub cycles: u64,
    pub skipped_releases: u64,
    /// Wake-ups later than half the period, skipped releases included: the misses the bare
    /// loop itself would have against the controller's default deadline budget (T/2), the floor
    /// armloop's own deadline misses are held to.
    pub late_over_half_period: u64,
    pub rt: RtReport,
}

impl BareRun {
    /// [`BareRun::late_over_half_period`] as a share of the releases (cycles and skipped), %.
    pub fn late_over_half_period_percent(&self) -> f64 {
        let releases = (self.cycles + self.skipped_releases).max(1);
        100.0 * self.late_over_half_period as f64 / releases as f64
    }
}

/// A bare periodic loop: sleep to the release, note the wake-up latency, nothing else.
pub fn run_bare(
    period_ns: u64,
    duration_ns: u64,
    rt: &RtRequest,
    stop: &TerminationFlag,
) -> Result<BareRun, ToolError> {
    let mut hist = LatencyHistogram::new()?;
    let (_guard, rt_report) = apply_rt_setup("bare-loop", rt);
    let mut clock = MonotonicClock;
    let t0 = (clock.now_ns() / period_ns + 2) * period_ns;
    let mut ticker = Ticker::new(t0, period_ns)?;
    let total = duration_ns / period_ns;
    let mut cycles = 0u64;
    let mut late = 0u64;
    while !stop.is_raised() {
        let Some(r) = ticker.wait_next(&mut clock) else {
            continue;
        };
        if r.index >= total {
            break;
        }
        let latency_ns = r.wakeup_latency_ns();
        hist.record_ns(latency_ns);
        late += u64::from(latency_ns > period_ns / 2);
        cycles += 1;
    }
    let skipped_releases = ticker.skipped_total();
    Ok(BareRun {
        wakeup_us: hist.percentiles_us(),
        cycles,
        skipped_releases,
        late_over_half_period: late + skipped_releases,
        rt: rt_report,
    })
}

/// The duration of one step of something (µs).
#[derive(Debug, Clone, serde::Serialize)]
pub struct StepTiming {
    /// "law <name>" or "controller cycle".
    pub what: String,
    /// The scenario it was built from.
    pub scenario: String,
    pub step_us: Percentiles,
}

/// Times `iterations` steps of every law found in the shipped scenarios (the first scenario of
/// each law), and of the default scenario's whole controller cycle without IPC.
pub fn time_law_steps(
    iterations: u64,
    rt: &RtRequest,
) -> Result<(Vec<StepTiming>, RtReport), ToolError> {
    let (_guard, rt_report) = apply_rt_setup("law-steps", rt);
    let mut out = Vec::new();
    let mut seen = Vec::new();
    for (name, _) in scenarios::BUILTIN_SCENARIOS {
        let Ok(s) = Scenario::builtin(name) else {
            continue;
        };
        let Some((mut law, mut m, _)) = registry::probe(&s, 0.0, arm_model::Vec2::zeros()) else {
            continue;
        };
        let law_name = law.name();
        if seen.contains(&law_name) {
            continue;
        }
        seen.push(law_name);
        let mut trajectory = s.trajectory.as_ref().and_then(Trajectory::from_config);
        let period_s = s.timing.period_ns() as f64 * 1e-9;
        let span = trajectory
            .as_ref()
            .map_or(period_s, |t| t.duration_s().max(period_s));
        let mut events = EventLog::with_capacity(64);
        // Only the law's step is timed; the reference is sampled before the clock starts.
        let mut hist = LatencyHistogram::new()?;
        let warm_up = iterations / 10;
        for k in 0..warm_up + iterations {
            let t = (k as f64 * period_s) % span;
            m.t_s = t;
            let reference = trajectory.as_mut().map(|tr| tr.sample(t));
            let mut ctx = LawContext::new(0, &mut events);
            let a = MonotonicClock::now();
            let _ = std::hint::black_box(law.step(
                std::hint::black_box(&m),
                reference.as_ref(),
                period_s,
                &mut ctx,
            ));
            let b = MonotonicClock::now();
            if k >= warm_up {
                hist.record_ns(b.saturating_sub(a));
            }
        }
        let step_us = hist.percentiles_us();
        out.push(StepTiming {
            what: format!("law {law_name}"),
            scenario: s.name.clone(),
            step_us,
        });
    }
    let s = Scenario::builtin(scenarios::DEFAULT_SCENARIO)?;
    if let Ok(mut cycle) = ControllerCycle::from_scenario(&s) {
        // Closed loop on the scenario's emulated plant (stepped outside the timed part), so the
        // cycle runs the law as in a real run instead of braking on a frozen plant.
        let mut plant = plant_emulator::registry::build(&s)
            .map_err(|e| ToolError::RunFailed(format!("plant: {e}")))?;
        let mut events = EventLog::with_capacity(4096);
        let period_ns = s.timing.period_ns();
        let base_ns = 1_000_000_000u64;
        let mut frame = SensorFrame::zeroed();
        let mut enabled = 0u64;
        let mut hist = LatencyHistogram::new()?;
        let warm_up = iterations / 10;
        for k in 0..warm_up + iterations {
            let now = base_ns + k * period_ns;
            let Some(sample) = plant
                .read(now)
                .map_err(|e| ToolError::RunFailed(e.to_string()))?
                .sample()
            else {
                continue;
            };
            let reading = sample.reading;
            frame.q = reading.q;
            frame.applied_tau = reading.applied_tau;
            frame.header.sequence = k + 1;
            frame.header.sample_time_ns = now;
            frame.header.publish_time_ns = now;
            let t_s = k as f64 * period_ns as f64 * 1e-9;
            let a = MonotonicClock::now();
            let out = cycle.step(t_s, now + 1_000, Some(&frame), &mut events);
            let b = MonotonicClock::now();
            if k >= warm_up {
                hist.record_ns(b.saturating_sub(a));
            }
            if out.flags & ipc_types::command_flags::ENABLE != 0 {
                enabled += 1;
                let act = Actuation {
                    mode: CommandMode::JointTorque,
                    tau: [out.tau[0], out.tau[1]],
                    motor: [0.0; 4],
                    aux: [0.0; 2],
                };
                plant
                    .write(&act, now)
                    .map_err(|e| ToolError::RunFailed(e.to_string()))?;
            } else {
                plant.safe_stop();
            }
        }
        if enabled < iterations / 2 {
            return Err(ToolError::RunFailed(format!(
                "the timed controller cycle braked on {} of {} steps: it would time the braking path, not the law",
                iterations + warm_up - enabled,
                iterations + warm_up
            )));
        }
        out.push(StepTiming {
            what: "controller cycle (no IPC)".to_string(),
            scenario: s.name.clone(),
            step_us: hist.percentiles_us(),
        });
    }
    Ok((out, rt_report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_law_and_the_closed_loop_cycle_are_timed() {
        let rt = RtRequest {
            fifo_priority: None,
            cpu: None,
            lock_memory: false,
            hold_cpu_dma_latency: false,
            housekeeping_cpus: None,
        };
        let (steps, _) = time_law_steps(2_000, &rt).unwrap();
        assert!(steps.iter().any(|s| s.what == "law method1"), "{steps:?}");
        let cycle = steps
            .iter()
            .find(|s| s.what == "controller cycle (no IPC)")
            .unwrap();
        assert_eq!(cycle.step_us.count, 2_000);
    }
}
