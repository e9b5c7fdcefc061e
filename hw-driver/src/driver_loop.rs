//! The one driver loop: serves `hil/<arm>/sensor` and `hil/<arm>/command` for any [`Hardware`].
//!
//! Per tick k (released at t0 + k T by our own absolute-time schedule):
//! sample the sensors and publish a SensorFrame → take every command that arrived (validate,
//! sequence check, round trip) → command watchdog → apply the newest command (zero-order hold
//! until the next tick) or brake. Nothing here allocates after start-up.

use crate::command_guard::{CommandGuard, Decision, DriveState};
use crate::error::DriverError;
use crate::hardware::{Hardware, SensorReading};
use crate::options::DriverOptions;
use crate::report::DriverReport;
use crate::timing_log::TickSample;
use armloop_rt::{
    apply_rt_setup, Clock, EventLog, LatencyHistogram, MonotonicClock, RtRequest, TerminationFlag,
    Ticker,
};
use ipc_types::{create_node, open_service, sensor_status, CommandFrame, IpcError, SensorFrame};
use ipc_types::{EventKind, EventSignal, EventWait};

/// How the driver loop runs.
#[derive(Debug, Clone)]
pub struct DriverConfig {
    /// Channels `hil/<arm_name>/...`.
    pub arm_name: String,
    /// Node role shown to other processes ("plant-emulator", "hw-driver-<backend>").
    pub role: String,
    /// Tick period (ns).
    pub period_ns: u64,
    /// Brake when no fresh command arrived for this long (ns).
    pub command_timeout_ns: u64,
    /// Brake after this many invalid commands in a row.
    pub invalid_command_limit: u32,
    /// Real-time set-up of the loop thread.
    pub rt: RtRequest,
    /// Stop after this many ticks (None: until SIGINT/SIGTERM).
    pub max_ticks: Option<u64>,
}

/// The sensor frame (payload and status bits; header left to the caller) for a reading taken
/// in drive state `state`. Public so that the offline simulator builds frames exactly as the
/// driver loop does.
pub fn sensor_frame(r: &SensorReading, state: DriveState, invalid_in_a_row: u32) -> SensorFrame {
    let mut f = SensorFrame::zeroed();
    f.q = r.q;
    if let Some(dq) = r.dq {
        f.dq = dq;
        f.status |= sensor_status::HAS_VELOCITY;
    }
    f.tau_act = r.tau_act;
    f.motor_current = r.motor_current;
    f.handle_force = r.handle_force;
    f.applied_tau = r.applied_tau;
    if r.deadman_closed {
        f.status |= sensor_status::DEADMAN_CLOSED;
    }
    f.invalid_commands = invalid_in_a_row;
    f.status |= match state {
        DriveState::Running => 0,
        DriveState::WaitingForCommand => sensor_status::BRAKED | sensor_status::WAITING_FOR_COMMAND,
        DriveState::Braked(crate::BrakeCause::CommandStale) => {
            sensor_status::BRAKED | sensor_status::COMMAND_STALE
        }
        DriveState::Braked(crate::BrakeCause::InvalidCommands) => {
            sensor_status::BRAKED | sensor_status::INVALID_COMMANDS
        }
        DriveState::Braked(crate::BrakeCause::StopRequested) => {
            sensor_status::BRAKED | sensor_status::STOP_REQUESTED
        }
    };
    f
}

fn refused_publisher(arm: &str, role: &str, service: &str, reason: String) -> IpcError {
    IpcError::PublisherCreate {
        service: service.to_string(),
        reason: if reason.contains("ExceedsMaxSupportedPublishers") {
            let running: Vec<String> = ipc_types::list_nodes()
                .into_iter()
                .filter(|p| {
                    p.alive
                        && p.arm() == arm
                        && p.role() != "controller"
                        && p.pid != std::process::id() as i32
                })
                .map(|p| format!("{} (pid {})", p.name, p.pid))
                .collect();
            format!(
                "another plant or driver already serves this arm: {}; stop it first or use another arm_name (this one is {role})",
                if running.is_empty() { "unknown process".to_string() } else { running.join(", ") }
            )
        } else {
            reason
        },
    }
}

/// Runs the driver loop for `hw` until `stop` is raised or `max_ticks` ran. The hardware is
/// safe-stopped on every way out.
pub fn run_driver<H: Hardware>(
    hw: &mut H,
    cfg: &DriverConfig,
    stop: &TerminationFlag,
) -> Result<DriverReport, DriverError> {
    run_driver_with(hw, cfg, stop, &DriverOptions::default())
}

/// [`run_driver`] with [`DriverOptions`].
pub fn run_driver_with<H: Hardware>(
    hw: &mut H,
    cfg: &DriverConfig,
    stop: &TerminationFlag,
    opts: &DriverOptions,
) -> Result<DriverReport, DriverError> {
    let node = create_node(&cfg.role, &cfg.arm_name)?;
    let sensor_service = open_service::<SensorFrame>(&node, &cfg.arm_name)?;
    let command_service = open_service::<CommandFrame>(&node, &cfg.arm_name)?;
    let sensor_name = ipc_types::service_name(&cfg.arm_name, ipc_types::ServiceKind::Sensor);
    let command_name = ipc_types::service_name(&cfg.arm_name, ipc_types::ServiceKind::Command);
    let publisher = sensor_service
        .publisher_builder()
        .create()
        .map_err(|e| refused_publisher(&cfg.arm_name, &cfg.role, &sensor_name, e.to_string()))?;
    let subscriber =
        command_service
            .subscriber_builder()
            .create()
            .map_err(|e| IpcError::SubscriberCreate {
                service: command_name,
                reason: e.to_string(),
            })?;

    // Sensor-triggered mode: wake the controller on each frame, wait for its answer.
    let (sensor_signal, command_wait) = if opts.sensor_triggered {
        (
            Some(EventSignal::attach(
                &node,
                &cfg.arm_name,
                EventKind::SensorEvent,
            )?),
            Some(EventWait::attach(
                &node,
                &cfg.arm_name,
                EventKind::CommandEvent,
            )?),
        )
    } else {
        (None, None)
    };
    let command_wait_ns = if opts.command_wait_ns == 0 {
        cfg.period_ns / 2
    } else {
        opts.command_wait_ns.min(cfg.period_ns)
    };
    let mut expect_command = false;
    let trigger = if opts.sensor_triggered {
        "sensor"
    } else {
        "timer"
    };
    let (mut timing_sink, timing_writer) = crate::timing_log::start(
        opts.hlog_dir.as_deref(),
        format!("{} of arm {}, {trigger} trigger", cfg.role, cfg.arm_name),
    )?;

    let mut guard = CommandGuard::new(cfg.command_timeout_ns, cfg.invalid_command_limit);
    let mut events = EventLog::with_capacity(4096);
    let mut tick_latency = LatencyHistogram::new()?;
    let mut round_trip = LatencyHistogram::new()?;
    let (_rt_guard, rt) = apply_rt_setup(&cfg.role, &cfg.rt);

    let mut clock = MonotonicClock;
    let now = clock.now_ns();
    let t0 = (now / cfg.period_ns + 2) * cfg.period_ns;
    let mut ticker = Ticker::new(t0, cfg.period_ns)?;
    let mut sequence = 0u64;
    let mut last_command_seq = 0u64;
    let mut last_command_sample_ns = 0u64;
    let mut last_round_trip_ns = 0u64;
    let (mut ticks, mut braked_ticks, mut sensor_frames) = (0u64, 0u64, 0u64);
    // A non-real-time thread watches the controller's process; the loop only reads a flag.
    let peer = armloop_rt::PeerWatch::start(&cfg.role)?;
    let my_pid = std::process::id();
    let mut controller_pid = 0u32;
    hw.safe_stop();
    let end_reason = loop {
        if stop.is_raised() {
            break "terminated";
        }
        if cfg.max_ticks.is_some_and(|m| ticks >= m) {
            break "max_ticks";
        }
        let Some(release) = ticker.wait_next(&mut clock) else {
            continue;
        };
        ticks += 1;
        tick_latency.record_ns(release.wakeup_latency_ns());
        guard.excuse_own_stall(release.skipped.saturating_mul(cfg.period_ns));

        if let Some(wait) = command_wait.as_ref() {
            // Forget wake-ups of commands already taken, so the wait below waits for this one.
            wait.drain();
        }

        // 1. Sample and publish.
        let sample_ns = clock.now_ns();
        let reading = match hw.read(release.release_ns) {
            Ok(r) => r,
            Err(e) => {
                hw.safe_stop();
                return Err(DriverError::Hardware(e));
            }
        };
        sequence += 1;
        let mut frame = sensor_frame(&reading, guard.state(), guard.consecutive_invalid());
        frame.header.sequence = sequence;
        frame.header.sender_pid = my_pid;
        frame.header.sample_time_ns = sample_ns;
        frame.header.echo_sequence = last_command_seq;
        frame.header.echo_sample_time_ns = last_command_sample_ns;
        frame.round_trip_ns = last_round_trip_ns;
        frame.command_frames_lost = guard.frames_lost;
        frame.header.publish_time_ns = clock.now_ns();
        if publisher.send_copy(frame).is_ok() {
            sensor_frames += 1;
        }
        if let Some(signal) = sensor_signal.as_ref() {
            signal.notify();
        }
        // Sensor mode: wait (with a deadline inside the period) for the command computed from
        // this frame, once the controller has been answering.
        if let (Some(wait), true) = (command_wait.as_ref(), expect_command) {
            let deadline = release.release_ns + command_wait_ns;
            let now = clock.now_ns();
            if deadline > now {
                wait.wait(deadline - now);
            }
        }
        let mut command_this_tick = false;

        // 2. Take every command that arrived since the last tick.
        let rx_ns = clock.now_ns();
        while let Ok(Some(sample)) = subscriber.receive() {
            let cmd = *sample.payload();
            if cmd.header.sender_pid != 0 && cmd.header.sender_pid != controller_pid {
                if controller_pid != 0 {
                    guard.new_controller();
                }
                controller_pid = cmd.header.sender_pid;
                peer.watch(controller_pid);
            }
            if guard.on_command(&cmd, rx_ns, &mut events) {
                last_command_seq = cmd.header.sequence;
                last_command_sample_ns = cmd.header.sample_time_ns;
                if cmd.header.echo_sample_time_ns > 0 {
                    last_round_trip_ns = rx_ns.saturating_sub(cmd.header.echo_sample_time_ns);
                    round_trip.record_ns(last_round_trip_ns);
                    timing_sink.push(TickSample::round_trip(
                        release.release_ns,
                        last_round_trip_ns,
                    ));
                }
                command_this_tick = true;
            }
        }

        expect_command = command_this_tick;
        timing_sink.push(TickSample::tick(
            release.release_ns,
            release.wakeup_latency_ns(),
        ));

        // 3. Watchdog, then apply or brake.
        if peer.is_dead() {
            guard.peer_died(rx_ns, &mut events);
        }
        match guard.decide(rx_ns, &mut events) {
            Decision::Apply(a) => {
                if let Err(e) = hw.write(&a, release.release_ns) {
                    hw.safe_stop();
                    return Err(DriverError::Hardware(e));
                }
            }
            Decision::Brake => {
                if guard.state() != DriveState::WaitingForCommand {
                    braked_ticks += 1;
                }
                hw.safe_stop();
            }
        }
    };
    hw.safe_stop();
    let timing_dropped = timing_sink.dropped;
    timing_writer.finish(timing_sink)?;

    Ok(DriverReport {
        ticks,
        skipped_releases: ticker.skipped_total(),
        sensor_frames,
        command_frames: guard.accepted,
        invalid_commands: guard.rejected,
        command_frames_lost: guard.frames_lost,
        braked_ticks,
        tick_latency_us: tick_latency.percentiles_us(),
        round_trip_us: round_trip.percentiles_us(),
        rt,
        events: events.records(),
        events_dropped: events.dropped(),
        end_reason: end_reason.to_string(),
        trigger: trigger.to_string(),
        timing_log_dropped: timing_dropped,
        command_timeout_ns: cfg.command_timeout_ns,
    })
}
