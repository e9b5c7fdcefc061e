//! The daemon's driver loop: serves `hil/<arm>/sensor` and `hil/<arm>/command` for any
//! [`Hardware`] by running [`DriverCore::tick`] on CLOCK_MONOTONIC. This file keeps only what
//! is the daemon's own: the iceoryx2 channels (and the sensor-trigger events), the real clock
//! and its absolute-time [`Ticker`], the watch on the controller's process, the timing log and
//! the allocation count of the loop thread.
//!
//! The loop allocates nothing on the system heap per tick: iceoryx2 0.10 allocates one small
//! `Rc` per sample sent, which the counting allocator (`armloop_rt::alloc_guard`, installed by
//! the plant binary) serves from its preallocated pool while the loop runs in an
//! [`RtSection`]; every other allocation on this thread is counted in the report
//! (`allocations_in_loop`), and a test asserts it stays 0 in steady state. One exception is
//! counted apart: in sensor-trigger mode iceoryx2's `Notifier::notify` rebuilds its listener
//! table (a `Vec` and the new connection) whenever a listener attaches or leaves, i.e. when the
//! controller starts or stops; those few allocations are `allocations_on_listener_change`.
//!
//! Who sends a command is iceoryx2's to say, not the payload's: each sample's publisher id is
//! looked up (once per new publisher, allocation-free, [`ipc_types::sender_of`]) to the
//! process of its node and its port name; only the controller's port ([`ipc_types::CONTROLLER_PORT`])
//! is listened to, and its process is the one the death watch follows. Commands of any other
//! publisher (a misconfigured tool on the channel) are dropped and counted
//! (`commands_from_others`): no ENABLE or REARM of theirs reaches the drive.

use crate::core::{CoreConfig, DriverCore, Port, TickTime};
use crate::counts::DriverCounts;
use crate::error::DriverError;
use crate::hardware::Hardware;
use crate::options::DriverOptions;
use crate::report::DriverReport;
use crate::timing_log::{TickSample, TimingSink};
use armloop_rt::alloc_guard::{
    counting_is_active, prefault_pool, thread_rt_alloc_stats, RtSection,
};
use armloop_rt::{
    apply_rt_setup, Clock, LatencyHistogram, MonotonicClock, PeerWatch, RtRequest, TerminationFlag,
    Ticker,
};
use iceoryx2::identifiers::UniquePublisherId;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ipc;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use ipc_types::{create_node, open_service, CommandFrame, IpcError, SensorFrame};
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
    /// Brake after this many invalid commands in a row ([`crate::INVALID_COMMAND_LIMIT`]).
    pub invalid_command_limit: u32,
    /// Real-time set-up of the loop thread.
    pub rt: RtRequest,
    /// Stop after this many ticks (None: until SIGINT/SIGTERM).
    pub max_ticks: Option<u64>,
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

/// The daemon's side of [`Port`]: iceoryx2 publisher and subscriber, the sensor-trigger
/// events, the peer watch.
struct IpcPort {
    publisher: Publisher<ipc::Service, SensorFrame, ()>,
    subscriber: Subscriber<ipc::Service, CommandFrame, ()>,
    /// The command service, to look publishers up in.
    command_service: PortFactory<ipc::Service, CommandFrame, ()>,
    /// The last publisher seen on the command channel and what iceoryx2 says it is.
    last_publisher: Option<(UniquePublisherId, Option<ipc_types::Sender>)>,
    /// The verified controller's process (of the command last returned).
    sender_pid: u32,
    /// Commands dropped because their publisher is not the controller's port.
    commands_from_others: u64,
    sensor_signal: Option<EventSignal>,
    command_wait: Option<EventWait>,
    /// Sensor mode: how long after the release the tick waits for its command (ns).
    command_wait_ns: u64,
    /// Sensor mode: the controller has been answering, so wait for its command.
    expect_command: bool,
    release_ns: u64,
    peer: PeerWatch,
    send_failures: u64,
    /// Heap allocations inside `notify` (iceoryx2 rebuilding its listener table).
    notify_heap: u64,
}

impl Port for IpcPort {
    fn publish(&mut self, frame: &SensorFrame) {
        if self.publisher.send_copy(*frame).is_err() {
            self.send_failures += 1;
        }
        if let Some(signal) = self.sensor_signal.as_ref() {
            let before = thread_rt_alloc_stats().heap;
            signal.notify();
            self.notify_heap += thread_rt_alloc_stats().heap - before;
        }
        // Sensor mode: wait (with a deadline inside the period) for the command computed from
        // this frame, once the controller has been answering.
        if let (Some(wait), true) = (self.command_wait.as_ref(), self.expect_command) {
            let deadline = self.release_ns + self.command_wait_ns;
            let now = MonotonicClock::now();
            if deadline > now {
                wait.wait(deadline - now);
            }
        }
    }

    fn next_command(&mut self) -> Option<CommandFrame> {
        loop {
            let sample = match self.subscriber.receive() {
                Ok(Some(sample)) => sample,
                _ => return None,
            };
            let id = sample.header().publisher_id();
            let sender = match self.last_publisher {
                Some((known, sender)) if known == id => sender,
                _ => {
                    let sender = ipc_types::sender_of(&self.command_service, id);
                    self.last_publisher = Some((id, sender));
                    sender
                }
            };
            match sender {
                Some(s) if s.is_controller && s.pid != 0 => {
                    self.sender_pid = s.pid;
                    return Some(*sample.payload());
                }
                // Not the controller's port, or a publisher already gone (its process cannot
                // be watched): not a command this drive takes.
                _ => self.commands_from_others += 1,
            }
        }
    }

    fn sender_pid(&self, _cmd: &CommandFrame) -> u32 {
        self.sender_pid
    }

    fn new_controller(&mut self, pid: u32) {
        self.peer.watch(pid);
    }

    fn peer_died(&mut self) -> bool {
        self.peer.is_dead()
    }
}

/// Runs the driver loop for `hw` until `stop` is raised or `max_ticks` ran. The hardware is
/// safe-stopped on every way out.
pub fn run_driver<H: Hardware>(
    hw: H,
    cfg: &DriverConfig,
    stop: &TerminationFlag,
) -> Result<DriverReport, DriverError> {
    run_driver_with(hw, cfg, stop, &DriverOptions::default())
}

/// [`run_driver`] with [`DriverOptions`].
pub fn run_driver_with<H: Hardware>(
    hw: H,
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
    let trigger = if opts.sensor_triggered {
        "sensor"
    } else {
        "timer"
    };
    let (mut timing_sink, timing_writer) =
        crate::timing_log::start(crate::timing_log::TimingLogConfig {
            dir: opts.hlog_dir.as_deref(),
            comment: format!("{} of arm {}, {trigger} trigger", cfg.role, cfg.arm_name),
            rotation: opts.hlog_rotation,
            live: opts.live_report.clone(),
        })?;
    let mut port = IpcPort {
        publisher,
        subscriber,
        command_service,
        last_publisher: None,
        sender_pid: 0,
        commands_from_others: 0,
        sensor_signal,
        command_wait,
        command_wait_ns: if opts.command_wait_ns == 0 {
            cfg.period_ns / 2
        } else {
            opts.command_wait_ns.min(cfg.period_ns)
        },
        expect_command: false,
        release_ns: 0,
        // A non-real-time thread watches the controller's process; the loop only reads a flag.
        peer: PeerWatch::start(&cfg.role)?,
        send_failures: 0,
        notify_heap: 0,
    };

    let mut tick_latency = LatencyHistogram::new()?;
    let mut round_trip = LatencyHistogram::new()?;
    let (_rt_guard, rt) = apply_rt_setup(&cfg.role, &cfg.rt);
    let mut clock = MonotonicClock;
    let core_cfg = CoreConfig {
        period_ns: cfg.period_ns,
        command_timeout_ns: cfg.command_timeout_ns,
        invalid_command_limit: cfg.invalid_command_limit,
        sender_pid: std::process::id(),
    };
    let mut core = DriverCore::start(hw, MonotonicClock, core_cfg)?;
    let t0 = (clock.now_ns() / cfg.period_ns + 2) * cfg.period_ns;
    let mut ticker = Ticker::new(t0, cfg.period_ns)?;

    // The sensor and command services are open and the hardware is started (systemd's
    // READY; a no-op without NOTIFY_SOCKET).
    armloop_rt::notify::ready(
        &cfg.role,
        &format!("{} of arm {}: serving", cfg.role, cfg.arm_name),
    );
    let counted = counting_is_active();
    prefault_pool();
    let allocations_before = thread_rt_alloc_stats();
    let process_before = armloop_rt::alloc_guard::rt_alloc_stats();
    timing_writer.begin_live(crate::live_report::LiveStatic {
        rt: rt.clone(),
        trigger: trigger.to_string(),
        command_timeout_ns: cfg.command_timeout_ns,
        heap_before: process_before.heap,
        pool_before: process_before.pool,
        counted,
    });
    let loop_result = {
        let _rt = RtSection::enter();
        run_ticks(
            &mut core,
            &mut port,
            &mut ticker,
            &mut clock,
            &mut timing_sink,
            (&mut tick_latency, &mut round_trip),
            cfg,
            stop,
        )
    };
    let allocations_after = thread_rt_alloc_stats();
    core.stop();
    // A fatal hardware error in the loop still ends with the loop's report (its events name
    // the fault): the run's report file needs it more than any other.
    let (end_reason, hw_fault) = match loop_result {
        Ok(reason) => (reason, None),
        Err(DriverError::Hardware(e)) => ("hardware_error", Some(e)),
        Err(e) => return Err(e),
    };
    let timing_dropped = timing_sink.dropped;
    timing_writer.finish(timing_sink)?;

    let report = DriverReport {
        counts: counts_now(&core, &port, &ticker, timing_dropped),
        tick_latency_us: tick_latency.percentiles_us(),
        round_trip_us: round_trip.percentiles_us(),
        rt,
        allocations_in_loop: counted.then(|| allocations_after.heap - allocations_before.heap),
        pool_allocations_in_loop: counted.then(|| allocations_after.pool - allocations_before.pool),
        allocations_on_listener_change: counted.then_some(port.notify_heap),
        events: core.events().records(),
        events_dropped: core.events().dropped(),
        end_reason: end_reason.to_string(),
        trigger: trigger.to_string(),
        command_timeout_ns: cfg.command_timeout_ns,
    };
    match hw_fault {
        None => Ok(report),
        Some(error) => Err(DriverError::HardwareFault {
            error,
            report: Box::new(report),
        }),
    }
}

/// The loop proper, on the real-time thread: wait for the release, tick, log the timing.
#[allow(clippy::too_many_arguments)]
fn run_ticks<H: Hardware>(
    core: &mut DriverCore<H, MonotonicClock>,
    port: &mut IpcPort,
    ticker: &mut Ticker,
    clock: &mut MonotonicClock,
    timing: &mut TimingSink,
    (tick_latency, round_trip): (&mut LatencyHistogram, &mut LatencyHistogram),
    cfg: &DriverConfig,
    stop: &TerminationFlag,
) -> Result<&'static str, DriverError> {
    loop {
        if stop.is_raised() {
            return Ok("terminated");
        }
        if cfg.max_ticks.is_some_and(|m| core.counters().ticks >= m) {
            return Ok("max_ticks");
        }
        // The systemd watchdog is fed only while this advances (armloop_rt::notify).
        armloop_rt::notify::beat();
        let Some(release) = ticker.wait_next(clock) else {
            continue;
        };
        tick_latency.record_ns(release.wakeup_latency_ns());
        if let Some(wait) = port.command_wait.as_ref() {
            // Forget wake-ups of commands already taken, so the tick waits for this one.
            wait.drain();
        }
        port.release_ns = release.release_ns;
        let at = TickTime {
            release_ns: release.release_ns,
            skipped: release.skipped,
        };
        let done = core.tick(at, port)?;
        port.expect_command = done.commands > 0;
        if let Some(rt_ns) = done.round_trip_ns {
            round_trip.record_ns(rt_ns);
            timing.push(TickSample::round_trip(release.release_ns, rt_ns));
        }
        timing.push(TickSample::tick(
            release.release_ns,
            release.wakeup_latency_ns(),
        ));
        if timing.wants_counts() {
            timing.store_counts(&counts_now(core, port, ticker, timing.dropped));
        }
    }
}

/// The loop's counters as of now: the periodic report's after each tick, the report's at exit.
fn counts_now<H: Hardware>(
    core: &DriverCore<H, MonotonicClock>,
    port: &IpcPort,
    ticker: &Ticker,
    timing_log_dropped: u64,
) -> DriverCounts {
    let guard = core.guard();
    let counters = core.counters();
    DriverCounts {
        ticks: counters.ticks,
        skipped_releases: ticker.skipped_total(),
        sensor_frames: counters.sensor_frames - port.send_failures.min(counters.sensor_frames),
        command_frames: guard.accepted,
        invalid_commands: guard.rejected,
        command_frames_lost: guard.frames_lost,
        braked_ticks: counters.braked_ticks,
        no_sample_ticks: counters.no_sample_ticks,
        hardware_transient_errors: counters.transient_errors,
        refused_mode_commands: counters.refused_mode,
        commands_from_others: port.commands_from_others,
        old_sample_commands: guard.old_sample,
        clamped_ticks: counters.clamped_ticks,
        timing_log_dropped,
    }
}
