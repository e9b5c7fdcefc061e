//! The controller daemon's set-up before its loop: channels, the telemetry writer, the wait
//! for the plant's first frame, the real-time set-up, the schedule aligned to the plant's
//! ticks, the peer watch and the operator's stop signal. Nothing here runs on the loop path.

use super::inject::FaultInjection;
use crate::cycle::ControllerCycle;
use crate::error::ControllerError;
use crate::telemetry::{self, TelemetrySink, TelemetryWriter};
use crate::timing::ControllerTiming;
use crate::trigger::SensorTrigger;
use armloop_rt::{
    apply_rt_setup, Clock, EventLog, HostFacts, PeerWatch, RtGuard, RtReport, TerminationFlag,
    Ticker, WakeClock,
};
use ipc_types::iceoryx2::node::Node;
use ipc_types::iceoryx2::port::publisher::Publisher;
use ipc_types::iceoryx2::port::subscriber::Subscriber;
use ipc_types::iceoryx2::prelude::ipc;
use ipc_types::{
    create_node, open_service, service_name, CommandFrame, IpcError, SensorFrame, ServiceKind,
    TelemetryFrame,
};
use scenarios::Scenario;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Everything the loop runs with, set up before it.
pub(crate) struct Daemon {
    pub commands: Publisher<ipc::Service, CommandFrame, ()>,
    pub sensors: Subscriber<ipc::Service, SensorFrame, ()>,
    pub telemetry_pub: Option<Publisher<ipc::Service, TelemetryFrame, ()>>,
    pub sink: TelemetrySink,
    pub writer: TelemetryWriter,
    pub timing: ControllerTiming,
    pub events: EventLog,
    /// Sleeps, or sleeps then spins, to each release (`[timing] wake`).
    pub clock: WakeClock,
    pub ticker: Ticker,
    pub sensor_trigger: Option<SensorTrigger>,
    pub sensor_mode: bool,
    pub peer: PeerWatch,
    pub operator_stop: Arc<AtomicBool>,
    pub my_pid: u32,
    /// The schedule's time zero (ns): scenario time counts from it.
    pub t0: u64,
    /// The newest frame received before the loop.
    pub pending: Option<SensorFrame>,
    pub _rt_guard: RtGuard,
    pub rt: RtReport,
    pub host: HostFacts,
    /// Kept alive for the ports' sake (dropped last).
    pub _node: Node<ipc::Service>,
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

/// The error of writing the telemetry file into `out`.
pub(crate) fn output_error(out: Option<&Path>, e: impl ToString) -> ControllerError {
    ControllerError::Output {
        file: out
            .map(|d| d.join("telemetry.csv").display().to_string())
            .unwrap_or_default(),
        reason: e.to_string(),
    }
}

/// Sets the daemon up for `scenario` (its `cycle` already checked): fails if a channel cannot
/// be opened or the plant sends nothing within the start timeout. In `service` mode the
/// telemetry and `.hlog` files rotate and the report is rewritten periodically (`[output]`).
pub(crate) fn set_up(
    scenario: &Scenario,
    cycle: &mut ControllerCycle,
    out: Option<&Path>,
    stop: &TerminationFlag,
    inject: &FaultInjection,
    service: bool,
) -> Result<Daemon, ControllerError> {
    let period_ns = scenario.timing.period_ns();
    let arm = &scenario.arm_name;
    let node = create_node("controller", arm)?;
    let sensor_service = open_service::<SensorFrame>(&node, arm)?;
    let command_service = open_service::<CommandFrame>(&node, arm)?;
    let telemetry_service = open_service::<TelemetryFrame>(&node, arm)?;
    // The plant takes commands only from a publisher of this name (ipc_types::identity).
    let commands = command_service
        .publisher_builder()
        .name(&ipc_types::controller_port_name())
        .create()
        .map_err(|e| {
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

    let (sink, writer) = telemetry::start_with(telemetry::WriterConfig {
        dir: out.map(Path::to_path_buf),
        rotation: scenario.output.rotation(service),
        report_every_ns: scenario.output.report_interval_ns(service),
    })
    .map_err(|e| output_error(out, e))?;
    let timing = ControllerTiming::new(scenario.timing.deadline_budget_ns())?;
    let mut events = EventLog::with_capacity(4096);
    let mut clock = WakeClock::sleep_then_spin(scenario.timing.spin_ns());

    // Wait (not real-time yet) for the plant's first frame, then align our releases to its ticks.
    let wait_start = clock.now_ns();
    let mut plant_pid = 0;
    let timeout_ns = (scenario.timing.start_timeout_s * 1e9) as u64;
    let first = loop {
        if stop.is_raised() {
            break None;
        }
        let mut newest = None;
        while let Ok(Some(s)) = sensors.receive() {
            newest = Some((*s.payload(), s.header().publisher_id()));
        }
        if let Some((frame, publisher)) = newest {
            // Who the plant is, iceoryx2 says (its publisher's node's process), not the payload.
            plant_pid = ipc_types::sender_of(&sensor_service, publisher)
                .map(|p| p.pid)
                .unwrap_or(frame.header.sender_pid);
            break Some(frame);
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
    let (rt_guard, rt) = apply_rt_setup(
        "controller",
        &scenario.rt.controller_request(&armloop_rt::allowed_cpus()),
    );
    let host = HostFacts::read();
    let phase_ns = (scenario.timing.controller_phase * period_ns as f64) as u64;
    let now = clock.now_ns();
    let anchor = first.map(|f| f.header.sample_time_ns).unwrap_or(now) + phase_ns;
    let t0 = anchor + (now.saturating_sub(anchor) / period_ns + 2) * period_ns;
    // Sensor-triggered mode (issue 6): the plant's frames release the cycles; times count from now.
    let sensor_mode = scenario.timing.trigger == scenarios::TriggerMode::Sensor;
    let t0 = if sensor_mode { now } else { t0 };
    let ticker = Ticker::new(t0, period_ns)?;
    let sensor_trigger = if sensor_mode {
        Some(SensorTrigger::attach(&node, arm, period_ns, t0)?)
    } else {
        None
    };

    // A non-real-time thread watches the plant's process; the loop only reads a flag.
    let peer = PeerWatch::start("controller")?;
    if first.is_some() {
        peer.watch(plant_pid);
    }
    // SIGUSR1 is the operator's stop button: a controlled stop, latched, reported.
    let operator_stop = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGUSR1, Arc::clone(&operator_stop))
        .map_err(armloop_rt::RtError::Signals)?;
    inject.on_start(cycle, clock.now_ns(), &mut events);
    // Frames that queued up during the set-up above (mlockall, threads, services: several ms,
    // more than the subscriber buffer holds at 10 kHz) were not lost in the loop: start the
    // loop from the newest one, so the sequence-gap watchdog counts only the loop's gaps.
    let mut pending = first;
    while let Ok(Some(s)) = sensors.receive() {
        pending = Some(*s.payload());
    }
    Ok(Daemon {
        commands,
        sensors,
        telemetry_pub,
        sink,
        writer,
        timing,
        events,
        clock,
        ticker,
        sensor_trigger,
        sensor_mode,
        peer,
        operator_stop,
        my_pid: std::process::id(),
        t0,
        pending,
        _rt_guard: rt_guard,
        rt,
        host,
        _node: node,
    })
}
