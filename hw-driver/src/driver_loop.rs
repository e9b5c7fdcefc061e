//! The one driver loop: serves `hil/<arm>/sensor` and `hil/<arm>/command` for any [`Hardware`].
//!
//! Per tick k (released at t0 + k T by our own absolute-time schedule):
//! sample the sensors and publish a SensorFrame → take every command that arrived (validate,
//! sequence check, round trip) → command watchdog → apply the newest command (zero-order hold
//! until the next tick) or brake. Nothing here allocates after start-up.

use crate::command_guard::{CommandGuard, Decision, DriveState};
use crate::error::DriverError;
use crate::hardware::{Hardware, SensorReading};
use crate::report::DriverReport;
use armloop_rt::{
    apply_rt_setup, Clock, EventLog, LatencyHistogram, MonotonicClock, RtRequest,
    TerminationFlag, Ticker,
};
use ipc_types::{
    create_node, open_service, sensor_status, CommandFrame, IpcError, SensorFrame,
};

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

fn sensor_frame(r: &SensorReading, state: DriveState, invalid_in_a_row: u32) -> SensorFrame {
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

fn refused_publisher(service: &str, reason: String) -> IpcError {
    IpcError::PublisherCreate {
        service: service.to_string(),
        reason: if reason.contains("ExceedsMaxSupportedPublishers") {
            format!("another plant or driver already serves this arm ({reason}); stop it first or use another arm_name")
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
    let node = create_node(&cfg.role, &cfg.arm_name)?;
    let sensor_service = open_service::<SensorFrame>(&node, &cfg.arm_name)?;
    let command_service = open_service::<CommandFrame>(&node, &cfg.arm_name)?;
    let sensor_name = ipc_types::service_name(&cfg.arm_name, ipc_types::ServiceKind::Sensor);
    let command_name = ipc_types::service_name(&cfg.arm_name, ipc_types::ServiceKind::Command);
    let publisher = sensor_service
        .publisher_builder()
        .create()
        .map_err(|e| refused_publisher(&sensor_name, e.to_string()))?;
    let subscriber = command_service
        .subscriber_builder()
        .create()
        .map_err(|e| IpcError::SubscriberCreate {
            service: command_name,
            reason: e.to_string(),
        })?;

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
        frame.header.sample_time_ns = sample_ns;
        frame.header.echo_sequence = last_command_seq;
        frame.header.echo_sample_time_ns = last_command_sample_ns;
        frame.round_trip_ns = last_round_trip_ns;
        frame.command_frames_lost = guard.frames_lost;
        frame.header.publish_time_ns = clock.now_ns();
        if publisher.send_copy(frame).is_ok() {
            sensor_frames += 1;
        }

        // 2. Take every command that arrived since the last tick.
        let rx_ns = clock.now_ns();
        while let Ok(Some(sample)) = subscriber.receive() {
            let cmd = *sample.payload();
            if guard.on_command(&cmd, rx_ns, &mut events) {
                last_command_seq = cmd.header.sequence;
                last_command_sample_ns = cmd.header.sample_time_ns;
                if cmd.header.echo_sample_time_ns > 0 {
                    last_round_trip_ns = rx_ns.saturating_sub(cmd.header.echo_sample_time_ns);
                    round_trip.record_ns(last_round_trip_ns);
                }
            }
        }

        // 3. Watchdog, then apply or brake.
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
    })
}
