//! The controller daemon: the start-up check of a scenario, then set-up (`setup`: channels,
//! real-time set-up, the absolute-time schedule), the real-time loop (`run_loop`: newest
//! sensor → cycle → publish command → record), and the brake tail and report (here). Faults
//! injected on purpose for tests sit behind their own seam (`inject`).

mod inject;
mod run_loop;
mod service_run;
mod setup;

pub use inject::{FaultInjection, PanicSite, EMULATOR_ROLE};
pub use service_run::run_controller_service;

use crate::cycle::ControllerCycle;
use crate::error::ControllerError;
use crate::joint_reference::joint_reference;
use crate::report::{ControllerReport, IpcSummary, RtSummary, SafetySummary};
use armloop_rt::{Clock, TerminationFlag};
use ipc_types::{command_flags, CommandFrame};
use scenarios::Scenario;
use std::path::Path;

/// Cycles of BRAKE commands sent after the last cycle, so the plant holds before we go.
const STOP_CYCLES: u64 = 5;

/// Checks before anything starts that the law can be built from its table and fits the
/// scenario (the law registry), and that the whole time reference, if the law tracks one, is
/// reachable on the law's elbow branch.
pub fn check_scenario(s: &Scenario, file: &str) -> Result<ControllerCycle, ControllerError> {
    let cycle = ControllerCycle::with_law(s, crate::laws::build(s, file)?);
    let arm = arm_model::Arm::new(&s.arm);
    let elbow = cycle.law().elbow();
    let duration = run_duration_s(s, &cycle);
    let steps = (duration / 1e-3).ceil() as u64;
    // Sampling may advance a stateful trajectory (the Matsuoka oscillator): check a copy.
    let Some(mut trajectory) = cycle
        .trajectory()
        .filter(|_| cycle.law().tracks_reference())
        .cloned()
    else {
        return Ok(cycle);
    };
    for k in 0..=steps {
        let t = (k as f64 * 1e-3).min(duration);
        // Joint references need no IK; Cartesian ones must be reachable on the law's branch.
        let crate::trajectory::Reference::Cartesian(r) = trajectory.sample(t) else {
            continue;
        };
        if let Err(e) = joint_reference(&arm, &r, elbow) {
            return Err(ControllerError::Unreachable {
                file: file.to_string(),
                t_s: t,
                x: r.p[0],
                y: r.p[1],
                reason: e.to_string(),
            });
        }
    }
    Ok(cycle)
}

/// The run length: the scenario's `duration_s`, or one whole trajectory.
pub fn run_duration_s(s: &Scenario, cycle: &ControllerCycle) -> f64 {
    // Validation requires `duration_s` when there is no time trajectory.
    s.timing
        .duration_s
        .or_else(|| cycle.trajectory().map(|t| t.duration_s()))
        .unwrap_or(0.0)
}

/// Runs the controller daemon for `scenario` until its duration ran, a fault latched, or
/// `stop` was raised. Writes `telemetry.csv` into `out` (if given) and returns the report.
pub fn run_controller(
    scenario: &Scenario,
    file: &str,
    out: Option<&Path>,
    stop: &TerminationFlag,
) -> Result<ControllerReport, ControllerError> {
    run_controller_with(scenario, file, out, stop, &FaultInjection::default())
}

/// [`run_controller`] with deliberate faults: set-up, the real-time loop, then the brake
/// tail and the report.
pub fn run_controller_with(
    scenario: &Scenario,
    file: &str,
    out: Option<&Path>,
    stop: &TerminationFlag,
    inject: &FaultInjection,
) -> Result<ControllerReport, ControllerError> {
    let mut cycle = check_scenario(scenario, file)?;
    let period_ns = scenario.timing.period_ns();
    let duration_s = run_duration_s(scenario, &cycle);
    let total_cycles = (duration_s * 1e9 / period_ns as f64).round() as u64;
    let mut d = setup::set_up(scenario, &mut cycle, out, stop, inject, false)?;
    let end = guarded_loop(
        scenario,
        &mut d,
        &mut cycle,
        total_cycles,
        stop,
        inject,
        None,
    )?;
    report(scenario, file, &cycle, d, &end, out, duration_s)
}

/// The real-time loop of a set-up daemon (batch or service mode), guarded: injected faults
/// only once the plant is known to be the emulator (finding 12), and a panic in the loop (the
/// law, the cycle, a channel) unwinds to here, where the arm gets its BRAKE commands as on
/// any other way out and the panic becomes the daemon's error (finding 7).
fn guarded_loop(
    scenario: &Scenario,
    d: &mut setup::Daemon,
    cycle: &mut ControllerCycle,
    total_cycles: u64,
    stop: &TerminationFlag,
    inject: &FaultInjection,
    service: Option<&mut crate::service::ServiceLoop>,
) -> Result<run_loop::LoopEnd, ControllerError> {
    inject.check_plant(&scenario.arm_name, d.peer.pid())?;
    inject.start_side_panic(scenario.timing.period_ns())?;
    // Publishers, subscribers and (service mode) the control service are open.
    armloop_rt::notify::ready(
        "controller",
        &format!(
            "controller of arm {}: {} mode, {} us period",
            scenario.arm_name,
            if service.is_some() {
                "service"
            } else {
                "batch"
            },
            scenario.timing.period_us
        ),
    );
    let mut sequence = 0u64;
    let ended = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_loop::run_loop(d, cycle, total_cycles, stop, inject, &mut sequence, service)
    }));
    ended.map_err(|payload| {
        brake_tail(d, sequence);
        ControllerError::Panicked {
            message: armloop_rt::panic_message(payload.as_ref()),
        }
    })
}

/// Leaves the arm braked: [`STOP_CYCLES`] BRAKE commands on the schedule, numbered on from
/// `sequence`; returns the last sequence number sent.
fn brake_tail(d: &mut setup::Daemon, mut sequence: u64) -> u64 {
    for _ in 0..STOP_CYCLES {
        if d.ticker.wait_next(&mut d.clock).is_none() {
            continue;
        }
        sequence += 1;
        let mut cmd = CommandFrame::zeroed();
        cmd.header.sequence = sequence;
        cmd.header.sender_pid = d.my_pid;
        cmd.flags = command_flags::BRAKE;
        let now = d.clock.now_ns();
        cmd.header.sample_time_ns = now;
        cmd.header.publish_time_ns = now;
        let _ = d.commands.send_copy(cmd);
        if let Some(t) = d.sensor_trigger.as_ref() {
            t.command_sent();
        }
    }
    sequence
}

/// Leaves the arm braked ([`brake_tail`]), finishes the telemetry file and assembles the
/// report.
fn report(
    scenario: &Scenario,
    file: &str,
    cycle: &ControllerCycle,
    mut d: setup::Daemon,
    end: &run_loop::LoopEnd,
    out: Option<&Path>,
    duration_s: f64,
) -> Result<ControllerReport, ControllerError> {
    let period_ns = scenario.timing.period_ns();
    let sequence = brake_tail(&mut d, end.sequence);
    let telemetry_dropped = d.sink.dropped;
    let written = d
        .writer
        .finish(d.sink)
        .map_err(|e| setup::output_error(out, e))?;
    let wd = cycle.watchdog();
    Ok(ControllerReport {
        source: "controller".to_string(),
        pid: std::process::id(),
        scenario: scenario.name.clone(),
        law: cycle.law_name().to_string(),
        velocity_estimator: cycle.estimator_name(),
        period_us: scenario.timing.period_us,
        cycles: end.cycles,
        duration_s,
        end_reason: end.reason.to_string(),
        tracking: written.tracking,
        timing: {
            let sensor_skipped = d.sensor_trigger.as_ref().map_or(0, |t| t.skipped_total());
            // In sensor mode the ticker only paces the final brake commands: not a skip count.
            let skipped = if d.sensor_mode {
                sensor_skipped
            } else {
                d.ticker.skipped_total()
            };
            let mut t = d.timing.summary(skipped);
            t.trigger = scenario.timing.trigger.as_str().to_string();
            t
        },
        ipc: IpcSummary {
            sensor_frames: end.sensor_frames,
            command_frames: sequence,
            sensor_frames_lost: wd.frames_lost,
            command_frames_lost: end.command_frames_lost,
            invalid_frames: wd.invalid_frames,
            held_cycles: wd.held_cycles,
            old_samples: wd.old_samples,
            telemetry_rows: written.rows,
            telemetry_dropped,
        },
        rt: RtSummary {
            obtained: d.rt.clone(),
            allocations_in_loop: end.allocations_in_loop,
            pool_allocations_in_loop: end.pool_allocations_in_loop,
            pool_high_water: end.pool_high_water,
            loop_cpu_share: end.loop_cpu_share,
            wake: wake_label(&scenario.timing),
            host: d.host.clone(),
        },
        safety: SafetySummary {
            events: d.events.records(),
            events_dropped: d.events.dropped(),
            events_forgotten: d.events.forgotten(),
            fault: cycle.fault().map(str::to_string),
            sensor_stale_cycles: crate::cycle::watchdog_config(&scenario.safety, period_ns)
                .sensor_stale_cycles,
        },
        provenance: Some(crate::report::provenance_of(file)),
    })
}

/// `rt.wake` of a report: "sleep", or "sleep_spin 50 us".
fn wake_label(t: &scenarios::TimingConfig) -> String {
    match t.wake {
        scenarios::WakeMode::Sleep => t.wake.as_str().to_string(),
        scenarios::WakeMode::SleepSpin => format!("{} {} us", t.wake.as_str(), t.spin_us),
    }
}

/// What the periodic report (service mode) knows before the loop starts: the fixed parts of
/// the report, with every count 0 (the writer thread fills them in).
fn live_static(
    scenario: &Scenario,
    file: &str,
    cycle: &ControllerCycle,
    d: &setup::Daemon,
) -> crate::live_report::LiveStatic {
    let period_ns = scenario.timing.period_ns();
    let zero = crate::tracking::TrackingStats::default().summary();
    let mut timing = d.timing.summary(0);
    timing.trigger = scenario.timing.trigger.as_str().to_string();
    let now = armloop_rt::alloc_guard::rt_alloc_stats();
    crate::live_report::LiveStatic {
        template: ControllerReport {
            source: "controller".to_string(),
            pid: std::process::id(),
            scenario: scenario.name.clone(),
            law: cycle.law_name().to_string(),
            velocity_estimator: cycle.estimator_name(),
            period_us: scenario.timing.period_us,
            cycles: 0,
            duration_s: 0.0,
            end_reason: "running".to_string(),
            tracking: zero,
            timing,
            ipc: IpcSummary {
                sensor_frames: 0,
                command_frames: 0,
                sensor_frames_lost: 0,
                command_frames_lost: 0,
                invalid_frames: 0,
                held_cycles: 0,
                old_samples: 0,
                telemetry_rows: 0,
                telemetry_dropped: 0,
            },
            rt: RtSummary {
                obtained: d.rt.clone(),
                allocations_in_loop: 0,
                pool_allocations_in_loop: 0,
                pool_high_water: 0,
                loop_cpu_share: 0.0,
                wake: wake_label(&scenario.timing),
                host: d.host.clone(),
            },
            safety: SafetySummary {
                events: Vec::new(),
                events_dropped: 0,
                events_forgotten: 0,
                fault: None,
                sensor_stale_cycles: crate::cycle::watchdog_config(&scenario.safety, period_ns)
                    .sensor_stale_cycles,
            },
            provenance: Some(crate::report::provenance_of(file)),
        },
        budget_ns: scenario.timing.deadline_budget_ns(),
        heap_before: now.heap,
        pool_before: now.pool,
    }
}
