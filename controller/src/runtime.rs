//! The controller daemon's loop: channels, real-time set-up, the absolute-time schedule, and
//! the per-cycle sequence read newest sensor → cycle → publish command → record.

use crate::alloc_guard::{prefault_pool, rt_alloc_stats, RtSection};
use crate::cycle::ControllerCycle;
use crate::error::ControllerError;
use crate::joint_reference::joint_reference;
use crate::report::{ControllerReport, IpcSummary, RtSummary, SafetySummary};
use crate::telemetry;
use crate::timing::ControllerTiming;
use crate::trigger::SensorTrigger;
use armloop_rt::{
    apply_rt_setup, Clock, EventLog, HostFacts, MonotonicClock, TerminationFlag, Ticker,
};
use ipc_types::{
    command_flags, create_node, open_service, service_name, CommandFrame, IpcError, SensorFrame,
    ServiceKind, TelemetryFrame,
};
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
    let Some(mut trajectory) = cycle.trajectory().filter(|_| cycle.law().tracks_reference()).cloned() else {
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

fn publisher_refused(arm: &str, service: String, reason: String) -> IpcError {
    let reason = if reason.contains("ExceedsMaxSupportedPublishers") {
        let running: Vec<String> = ipc_types::live_peers(arm, "controller")
            .iter()
            .map(|p| format!("{} (pid {})", p.name, p.pid))
            .collect();
        format!(
            "another controller already commands this arm: {}; stop it first or use another arm_name",
            if running.is_empty() { "unknown process".to_string() } else { running.join(", ") }
        )
    } else {
        reason
    };
    IpcError::PublisherCreate { service, reason }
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

/// Faults the controller injects on purpose, for fault-injection tests of the plant side.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultInjection {
    /// From this cycle on, every command carries a NaN torque (the plant must reject them).
    pub nan_command_after_cycles: Option<u64>,
    /// Explicit re-arm: the first commands carry `REARM`, releasing a brake the plant latched
    /// under a previous controller (event `rearmed`).
    pub rearm: bool,
}

/// Cycles that carry `REARM` after a `--rearm` start.
const REARM_CYCLES: u64 = 10;

/// [`run_controller`] with deliberate faults.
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
    let arm = &scenario.arm_name;

    let node = create_node("controller", arm)?;
    let sensor_service = open_service::<SensorFrame>(&node, arm)?;
    let command_service = open_service::<CommandFrame>(&node, arm)?;
    let telemetry_service = open_service::<TelemetryFrame>(&node, arm)?;
    let commands = command_service.publisher_builder().create().map_err(|e| {
        publisher_refused(arm, service_name(arm, ServiceKind::Command), e.to_string())
    })?;
    let sensors =
        sensor_service
            .subscriber_builder()
            .create()
            .map_err(|e| IpcError::SubscriberCreate {
                service: service_name(arm, ServiceKind::Sensor),
                reason: e.to_string(),
            })?;
    // Telemetry is lossy and optional: a refused publisher (a second recorder) is not fatal.
    let telemetry_pub = telemetry_service.publisher_builder().create().ok();

    let (mut sink, writer) = telemetry::start(out).map_err(|e| ControllerError::Output {
        file: out
            .map(|d| d.join("telemetry.csv").display().to_string())
            .unwrap_or_default(),
        reason: e.to_string(),
    })?;
    let mut timing = ControllerTiming::new(scenario.timing.deadline_budget_ns())?;
    let mut events = EventLog::with_capacity(4096);
    let mut clock = MonotonicClock;

    // Wait (not real-time yet) for the plant's first frame, then align our releases to its ticks.
    let wait_start = clock.now_ns();
    let timeout_ns = (scenario.timing.start_timeout_s * 1e9) as u64;
    let first = loop {
        if stop.is_raised() {
            break None;
        }
        let mut newest = None;
        while let Ok(Some(s)) = sensors.receive() {
            newest = Some(*s.payload());
        }
        if newest.is_some() {
            break newest;
        }
        if clock.now_ns() - wait_start > timeout_ns {
            let _ = writer.finish(sink);
            return Err(ControllerError::NoPlant {
                service: service_name(arm, ServiceKind::Sensor),
                timeout_s: scenario.timing.start_timeout_s,
            });
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    };
    let (_rt_guard, rt) = apply_rt_setup("controller", &scenario.rt.controller);
    let host = HostFacts::read();
    let phase_ns = (scenario.timing.controller_phase * period_ns as f64) as u64;
    let now = clock.now_ns();
    let anchor = first.map(|f| f.header.sample_time_ns).unwrap_or(now) + phase_ns;
    let t0 = anchor + (now.saturating_sub(anchor) / period_ns + 2) * period_ns;
    // Sensor-triggered mode (issue 6): the plant's frames release the cycles; times count from now.
    let sensor_mode = scenario.timing.trigger == scenarios::TriggerMode::Sensor;
    let t0 = if sensor_mode { now } else { t0 };
    let mut ticker = Ticker::new(t0, period_ns)?;
    let mut sensor_trigger = if sensor_mode {
        Some(SensorTrigger::attach(&node, arm, period_ns, t0)?)
    } else {
        None
    };

    // A non-real-time thread watches the plant's process; the loop only reads a flag.
    let peer = armloop_rt::PeerWatch::start("controller")?;
    if let Some(f) = first.as_ref() {
        peer.watch(f.header.sender_pid);
    }
    let my_pid = std::process::id();
    // SIGUSR1 is the operator's stop button: a controlled stop, latched, reported.
    let operator_stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    signal_hook::flag::register(
        signal_hook::consts::SIGUSR1,
        std::sync::Arc::clone(&operator_stop),
    )
    .map_err(armloop_rt::RtError::Signals)?;
    if inject.rearm {
        cycle.expect_rearm(REARM_CYCLES as u32 + 10);
        events.push(armloop_rt::Event {
            t_ns: clock.now_ns(),
            source: "controller",
            kind: "rearmed",
            reason: "started with --rearm: the first commands release a brake the plant latched",
            value: 0.0,
        });
    }
    // Frames that queued up during the set-up above (mlockall, threads, services: several ms,
    // more than the subscriber buffer holds at 10 kHz) were not lost in the loop: start the
    // loop from the newest one, so the sequence-gap watchdog counts only the loop's gaps.
    let mut first = first;
    while let Ok(Some(s)) = sensors.receive() {
        first = Some(*s.payload());
    }
    let mut pending = first;
    let mut sequence = 0u64;
    let mut cycles = 0u64;
    let mut sensor_frames = 0u64;
    let mut command_frames_lost = 0u64;
    prefault_pool();
    let allocations_before = rt_alloc_stats();
    let end_reason = {
        let _rt = RtSection::enter();
        loop {
            if stop.is_raised() {
                break "terminated";
            }
            let next = match sensor_trigger.as_mut() {
                Some(t) => t.wait_next(&mut clock, &sensors, &mut pending, |seq| {
                    cycle.observe_sequence(seq)
                }),
                None => ticker.wait_next(&mut clock),
            };
            let Some(release) = next else {
                continue;
            };
            if release.index >= total_cycles {
                break "completed";
            }
            // 1. The newest sensor frame (older ones queued behind it are superseded).
            let mut newest = pending.take();
            if let Some(f) = newest.as_ref() {
                cycle.observe_sequence(f.header.sequence);
            }
            while let Ok(Some(s)) = sensors.receive() {
                let f = *s.payload();
                cycle.observe_sequence(f.header.sequence);
                newest = Some(f);
            }
            let read_ns = clock.now_ns();
            // A plant that ends because we are both being stopped is not a fault.
            if peer.is_dead() && cycle.fault().is_none() && !stop.is_raised() {
                cycle.peer_died(read_ns, &mut events);
            }
            if operator_stop.load(std::sync::atomic::Ordering::Relaxed) && cycle.fault().is_none() {
                cycle.operator_stop(read_ns, &mut events);
            }
            // 2. Safety, law.
            let t_s = (release.release_ns - t0) as f64 * 1e-9;
            let out = cycle.step(t_s, read_ns, newest.as_ref(), &mut events);
            // 3. Publish the command.
            sequence += 1;
            let mut cmd = out.command(sequence, release.woke_ns);
            cmd.header.sender_pid = my_pid;
            if inject.rearm && cycles < REARM_CYCLES && out.flags & command_flags::ENABLE != 0 {
                cmd.flags |= command_flags::REARM;
            }
            if inject.nan_command_after_cycles.is_some_and(|n| cycles >= n) {
                cmd.tau[0] = f64::NAN;
            }
            cmd.header.publish_time_ns = clock.now_ns();
            let _ = commands.send_copy(cmd);
            if let Some(t) = sensor_trigger.as_ref() {
                t.command_sent();
            }
            let published_ns = clock.now_ns();
            // 4. Record.
            cycles += 1;
            let missed = timing.record_cycle(&release, published_ns);
            cycle.on_deadline(release.skipped, missed, published_ns, &mut events);
            if out.fresh {
                sensor_frames += 1;
                timing.record_sensor(
                    out.sensor_sample_ns,
                    read_ns,
                    published_ns,
                    out.round_trip_ns,
                );
            }
            if let Some(f) = newest.as_ref() {
                command_frames_lost = f.command_frames_lost;
            }
            let mut tf = out.telemetry(t_s, release.index, release.release_ns);
            tf.header.sequence = sequence;
            tf.header.sample_time_ns = release.woke_ns;
            tf.header.publish_time_ns = published_ns;
            tf.wakeup_latency_ns = release.wakeup_latency_ns();
            tf.execution_ns = published_ns.saturating_sub(release.woke_ns);
            tf.sensor_to_command_ns = published_ns.saturating_sub(out.sensor_sample_ns);
            sink.push(tf);
            if let Some(p) = telemetry_pub.as_ref() {
                let _ = p.send_copy(tf);
            }
            // A latched fault ends the run once the controlled stop reached the brake.
            if cycle.fault().is_some() && out.flags & command_flags::BRAKE != 0 {
                break "fault";
            }
        }
    };
    let after = rt_alloc_stats();
    let allocations_in_loop = after.heap - allocations_before.heap;
    let pool_allocations_in_loop = after.pool - allocations_before.pool;

    // Leave the arm braked: a few BRAKE commands on the schedule, then go.
    for _ in 0..STOP_CYCLES {
        if ticker.wait_next(&mut clock).is_none() {
            continue;
        }
        sequence += 1;
        let mut cmd = CommandFrame::zeroed();
        cmd.header.sequence = sequence;
        cmd.header.sender_pid = my_pid;
        cmd.flags = command_flags::BRAKE;
        let now = clock.now_ns();
        cmd.header.sample_time_ns = now;
        cmd.header.publish_time_ns = now;
        let _ = commands.send_copy(cmd);
        if let Some(t) = sensor_trigger.as_ref() {
            t.command_sent();
        }
    }

    let telemetry_dropped = sink.dropped;
    let written = writer.finish(sink).map_err(|e| ControllerError::Output {
        file: out
            .map(|d| d.join("telemetry.csv").display().to_string())
            .unwrap_or_default(),
        reason: e.to_string(),
    })?;
    let wd = cycle.watchdog();
    Ok(ControllerReport {
        source: "controller".to_string(),
        pid: std::process::id(),
        scenario: scenario.name.clone(),
        law: cycle.law_name().to_string(),
        velocity_estimator: cycle.estimator_name(),
        period_us: scenario.timing.period_us,
        cycles,
        duration_s,
        end_reason: end_reason.to_string(),
        tracking: written.tracking,
        timing: {
            let sensor_skipped = sensor_trigger.as_ref().map_or(0, |t| t.skipped_total());
            // In sensor mode the ticker only paces the final brake commands: not a skip count.
            let skipped = if sensor_mode {
                sensor_skipped
            } else {
                ticker.skipped_total()
            };
            let mut t = timing.summary(skipped);
            t.trigger = scenario.timing.trigger.as_str().to_string();
            t
        },
        ipc: IpcSummary {
            sensor_frames,
            command_frames: sequence,
            sensor_frames_lost: wd.frames_lost,
            command_frames_lost,
            invalid_frames: wd.invalid_frames,
            held_cycles: wd.held_cycles,
            telemetry_rows: written.rows,
            telemetry_dropped,
        },
        rt: RtSummary {
            obtained: rt,
            allocations_in_loop,
            pool_allocations_in_loop,
            pool_high_water: after.pool_high_water,
            host,
        },
        safety: SafetySummary {
            events: events.records(),
            events_dropped: events.dropped(),
            fault: cycle.fault().map(str::to_string),
            sensor_stale_cycles: scenario.safety.sensor_stale_cycles_at(period_ns),
        },
    })
}
