//! The service thread (not real-time): serves `hil/<arm>/control`, validates each request and
//! prepares its plans (`prepare`), hands the change to the loop and waits until the loop took
//! it, answers with a typed result; publishes `hil/<arm>/status` a few times a second and every
//! event on `hil/<arm>/events` as it comes; drops the plans the loop retired; and holds the
//! arm when a trajectory ends. It runs on its own iceoryx2 node, so nothing of it touches the
//! loop's ports.

use super::loop_side::{Change, ChangeKind};
use super::prepare::{Preparer, RequestError};
use super::shared::Shared;
use crate::plan::Plan;
use armloop_rt::{Clock, Event, MonotonicClock, TerminationFlag};
use ipc_types::iceoryx2::port::publisher::Publisher;
use ipc_types::iceoryx2::prelude::ipc;
use ipc_types::{
    create_node, open_control, open_service, ControlRequest, ControlResponse, EventFrame, IpcError,
    RequestKind, ServiceState, StatusFrame, Text,
};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// How often the status frame is published (ns): 5 Hz.
const STATUS_EVERY_NS: u64 = 200_000_000;
/// How long a request waits for the loop to take its change (ms).
const TAKE_TIMEOUT_MS: u64 = 1_000;
/// `rearm`: the arm is at rest when no joint moved more than [`REST_MOVE_RAD`] in this time.
const REST_WINDOW: Duration = Duration::from_millis(200);
/// ASSUMPTION: 0.01 rad in 0.2 s, 0.05 rad/s, and more than one count of the Micro-Box's
/// 980-count encoder (6.4 mrad), so that a joint dithering between two counts is at rest.
const REST_MOVE_RAD: f64 = 0.01;
/// The service thread's poll period: requests are answered within it (plus the loop's cycle).
const POLL: Duration = Duration::from_millis(2);
/// `rearm` needs a fresh sensor frame this recent (ns).
const REARM_FRESH_NS: u64 = 50_000_000;
/// `rearm` after a deadline fault needs this long without a missed release (ns).
/// ASSUMPTION: the deadline window's 1 s (`[safety.deadline] window_s` default).
const REARM_QUIET_NS: u64 = 1_000_000_000;

/// The running service thread.
pub struct ServerHandle {
    thread: JoinHandle<()>,
}

impl ServerHandle {
    /// Waits for the thread (it ends once the termination flag is raised).
    pub fn join(self) {
        let _ = self.thread.join();
    }
}

/// Everything the thread owns.
struct Server {
    arm: String,
    preparer: Preparer,
    shared: Arc<Shared>,
    inbox: rtrb::Producer<Change>,
    retired: rtrb::Consumer<Plan>,
    events_in: rtrb::Consumer<Event>,
    stop: TerminationFlag,
    t0_ns: u64,
    period_ns: u64,
    /// Law shown in the status: the one running or approached.
    law: &'static str,
    track_law: &'static str,
    request_seq: u64,
    status_seq: u64,
    event_seq: u64,
    /// `events.jsonl` in the run folder (None without one).
    event_log: Option<armloop_rt::RotatingFile>,
}

/// Starts the service thread for `arm`. The ports are opened before this returns, so a
/// refused service (a second controller) fails the start.
#[allow(clippy::too_many_arguments)]
pub fn spawn_server(
    arm: &str,
    preparer: Preparer,
    shared: Arc<Shared>,
    inbox: rtrb::Producer<Change>,
    retired: rtrb::Consumer<Plan>,
    events_in: rtrb::Consumer<Event>,
    stop: &TerminationFlag,
    t0_ns: u64,
    period_ns: u64,
    event_log: Option<armloop_rt::RotatingFile>,
) -> Result<ServerHandle, IpcError> {
    let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(), IpcError>>();
    let mut server = Server {
        arm: arm.to_string(),
        preparer,
        shared,
        inbox,
        retired,
        events_in,
        stop: stop.clone(),
        t0_ns,
        period_ns,
        law: "",
        track_law: "",
        request_seq: 0,
        status_seq: 0,
        event_seq: 0,
        event_log,
    };
    let thread = std::thread::Builder::new()
        .name("controller-service".to_string())
        .spawn(move || server.run(ready_tx))
        .map_err(|e| IpcError::NodeCreation {
            node: format!("controller-service/{arm}"),
            reason: format!("cannot start its thread: {e}"),
        })?;
    match ready_rx.recv() {
        Ok(Ok(())) => Ok(ServerHandle { thread }),
        Ok(Err(e)) => Err(e),
        Err(_) => Err(IpcError::NodeCreation {
            node: format!("controller-service/{arm}"),
            reason: "its thread ended before opening its services".to_string(),
        }),
    }
}

/// The `remote_request` event of a request that came from another host through a bridge
/// (a non-empty origin): `<request> from <origin>`. Every such request is logged, a refused
/// or malformed one too, so a person can tell who stopped or started an arm from afar.
fn remote_event(r: &ControlRequest) -> Option<EventFrame> {
    let origin = r.origin.as_str().unwrap_or("(origin not UTF-8)");
    if origin.is_empty() {
        return None;
    }
    let kind = RequestKind::from_raw(r.kind).map_or("an unknown request", RequestKind::as_str);
    let mut f = EventFrame::zeroed();
    f.source = Text::new("remote");
    f.kind = Text::new("remote_request");
    f.reason = Text::new(&format!("{kind} from {origin}"));
    Some(f)
}

impl Server {
    fn run(&mut self, ready: std::sync::mpsc::Sender<Result<(), IpcError>>) {
        let opened = (|| {
            let node = create_node("controller-service", &self.arm)?;
            let control = open_control(&node, &self.arm, true)?;
            let server = control
                .server_builder()
                .create()
                .map_err(|e| IpcError::ServiceOpen {
                    service: ipc_types::control_service_name(&self.arm),
                    reason: format!("{e:?} (another controller serves this arm?)"),
                })?;
            let status = open_service::<StatusFrame>(&node, &self.arm)?
                .publisher_builder()
                .create()
                .map_err(|e| IpcError::PublisherCreate {
                    service: format!("hil/{}/status", self.arm),
                    reason: e.to_string(),
                })?;
            let events = open_service::<EventFrame>(&node, &self.arm)?
                .publisher_builder()
                .create()
                .map_err(|e| IpcError::PublisherCreate {
                    service: format!("hil/{}/events", self.arm),
                    reason: e.to_string(),
                })?;
            Ok::<_, IpcError>((node, server, status, events))
        })();
        let (_node, server, status, events) = match opened {
            Ok(p) => {
                let _ = ready.send(Ok(()));
                p
            }
            Err(e) => {
                let _ = ready.send(Err(e));
                return;
            }
        };
        let mut clock = MonotonicClock;
        let mut next_status = 0u64;
        let mut last_state = ServiceState::Braked;
        while !self.stop.is_raised() {
            while self.retired.pop().is_ok() {}
            while let Ok(e) = self.events_in.pop() {
                let mut f = EventFrame::zeroed();
                f.source = Text::new(e.source.as_str());
                f.kind = Text::new(e.kind.as_str());
                f.reason = Text::new(e.reason);
                f.value = e.value;
                self.publish_event(&events, f, e.t_ns);
            }
            while let Ok(Some(request)) = server.receive() {
                // Who asked from another host is logged before what came of it.
                if let Some(f) = remote_event(request.payload()) {
                    self.publish_event(&events, f, clock.now_ns());
                }
                let (response, note) = self.answer(request.payload());
                let _ = request.send_copy(response);
                if let Some(f) = note {
                    self.publish_event(&events, f, clock.now_ns());
                }
            }
            let state = self.shared.state();
            if state != last_state {
                let mut f = EventFrame::zeroed();
                f.source = Text::new("controller");
                f.kind = Text::new("state");
                f.reason = Text::new(&format!(
                    "{} -> {}{}",
                    last_state.as_str(),
                    state.as_str(),
                    match self.shared.fault() {
                        "" => String::new(),
                        f => format!(" ({f})"),
                    }
                ));
                if state == ServiceState::Running {
                    self.law = self.track_law;
                }
                self.publish_event(&events, f, clock.now_ns());
                last_state = state;
            }
            // A trajectory that ended: hold where it ended (as `hold` would).
            if state == ServiceState::Running && self.shared.track_done.load(Ordering::Relaxed) {
                let _ = self.hold();
            }
            let now = clock.now_ns();
            if now >= next_status {
                next_status = now + STATUS_EVERY_NS;
                let _ = status.send_copy(self.status_frame(now));
            }
            std::thread::sleep(POLL);
        }
    }

    fn publish_event(
        &mut self,
        events: &Publisher<ipc::Service, EventFrame, ()>,
        mut f: EventFrame,
        t_ns: u64,
    ) {
        self.event_seq += 1;
        f.header.sequence = self.event_seq;
        f.header.sender_pid = std::process::id();
        f.header.sample_time_ns = t_ns;
        f.header.publish_time_ns = MonotonicClock.now_ns();
        let _ = events.send_copy(f);
        self.log_event(&f, t_ns);
    }

    /// Appends the event to `events.jsonl`, one JSON object a line, as it is published.
    fn log_event(&mut self, f: &EventFrame, t_ns: u64) {
        let Some(log) = self.event_log.as_mut() else {
            return;
        };
        let line = serde_json::json!({
            "t_ns": t_ns,
            "source": f.source.or_empty(),
            "kind": f.kind.or_empty(),
            "reason": f.reason.or_empty(),
            "value": f.value,
        });
        let mut bytes = line.to_string().into_bytes();
        bytes.push(b'\n');
        let written = log
            .write_record(&bytes, MonotonicClock.now_ns())
            .and_then(|()| log.flush());
        if let Err(e) = written {
            eprintln!("controller: warning: {e}");
        }
    }

    fn status_frame(&mut self, now: u64) -> StatusFrame {
        let s = &self.shared;
        self.status_seq += 1;
        let mut f = StatusFrame::zeroed();
        f.header.sequence = self.status_seq;
        f.header.sender_pid = std::process::id();
        f.header.sample_time_ns = now;
        f.header.publish_time_ns = now;
        f.state = s.state() as u32;
        f.plant_alive = u32::from(s.plant_alive.load(Ordering::Relaxed));
        f.fault = Text::new(s.fault());
        f.law = Text::new(self.law);
        f.uptime_ns = now.saturating_sub(self.t0_ns);
        f.period_ns = self.period_ns;
        f.cycles = s.cycles.load(Ordering::Relaxed);
        f.deadline_misses = s.misses.load(Ordering::Relaxed);
        f.frames_lost = s.frames_lost.load(Ordering::Relaxed);
        let (q, dq) = s.pose();
        f.q = q;
        f.dq = dq;
        f
    }

    /// The response to one request, and the operator event to publish if it changed something.
    fn answer(&mut self, r: &ControlRequest) -> (ControlResponse, Option<EventFrame>) {
        self.request_seq += 1;
        let result = r.validate().map_err(RequestError::from).and_then(|kind| {
            let message = match kind {
                RequestKind::Status => self.describe(),
                RequestKind::Start => {
                    let law = r.law.or_empty();
                    self.start(r.trajectory.or_empty(), (!law.is_empty()).then_some(law))?
                }
                RequestKind::Hold => self.hold()?,
                RequestKind::Stop => self.stop_arm()?,
                RequestKind::Rearm => self.rearm()?,
            };
            Ok((kind, message))
        });
        let mut resp = ControlResponse::new();
        resp.header.sequence = self.request_seq;
        resp.header.sender_pid = std::process::id();
        resp.header.echo_sequence = r.header.sequence;
        let now = MonotonicClock.now_ns();
        resp.header.sample_time_ns = now;
        resp.header.publish_time_ns = now;
        resp.state = self.shared.state() as u32;
        resp.fault = Text::new(self.shared.fault());
        let note = match result {
            Ok((kind, message)) => {
                resp.accepted = 1;
                resp.message = Text::new(&message);
                (kind != RequestKind::Status).then(|| {
                    let mut f = EventFrame::zeroed();
                    f.source = Text::new("operator");
                    f.kind = Text::new(kind.as_str());
                    f.reason = Text::new(&message);
                    f
                })
            }
            Err(e) => {
                resp.message = Text::new(&e.to_string());
                let mut f = EventFrame::zeroed();
                f.source = Text::new("operator");
                f.kind = Text::new("refused");
                f.reason = Text::new(&e.to_string());
                Some(f)
            }
        };
        (resp, note)
    }

    fn describe(&self) -> String {
        let s = &self.shared;
        let (q, _) = s.pose();
        format!(
            "state {}{}, law {}, uptime {:.1} s, period {} us, cycles {}, deadline misses {}, frames lost {}, plant {}, q = ({:.4}, {:.4}) rad",
            s.state().as_str(),
            match s.fault() {
                "" => String::new(),
                f => format!(" ({f})"),
            },
            if self.law.is_empty() { "none" } else { self.law },
            MonotonicClock.now_ns().saturating_sub(self.t0_ns) as f64 * 1e-9,
            self.period_ns / 1000,
            s.cycles.load(Ordering::Relaxed),
            s.misses.load(Ordering::Relaxed),
            s.frames_lost.load(Ordering::Relaxed),
            if s.plant_alive.load(Ordering::Relaxed) { "alive" } else { "dead" },
            q[0],
            q[1],
        )
    }

    fn wrong_state(&self, request: &'static str, why: &str) -> RequestError {
        RequestError::WrongState {
            request,
            state: self.shared.state().as_str(),
            why: why.to_string(),
        }
    }

    fn refuse_if_latched(&self, request: &'static str) -> Result<(), RequestError> {
        match self.shared.state() {
            ServiceState::Stopping | ServiceState::Faulted => Err(self.wrong_state(
                request,
                &format!("fault {} is latched; rearm first", self.shared.fault()),
            )),
            _ => Ok(()),
        }
    }

    fn start(&mut self, trajectory: &str, law: Option<&str>) -> Result<String, RequestError> {
        self.refuse_if_latched("start")?;
        let (q, _) = self.shared.pose();
        let (approach, track, target, cycles) = self.preparer.start_plans(trajectory, law, q)?;
        let name = track.law.name();
        let mut change = Change::bare(ChangeKind::Start);
        change.first = Some(approach);
        change.then = Some(track);
        change.target = target;
        change.min_approach_cycles = cycles;
        self.submit(change, "start")?;
        self.law = "hold";
        self.track_law = name;
        Ok(format!(
            "approaching ({:.4}, {:.4}) rad at <= {} rad/s, then {trajectory} with law {name}",
            target[0],
            target[1],
            super::prepare::APPROACH_SPEED_RAD_S
        ))
    }

    fn hold(&mut self) -> Result<String, RequestError> {
        self.refuse_if_latched("hold")?;
        let plan = self.preparer.hold_plan(None)?;
        let mut change = Change::bare(ChangeKind::Hold);
        change.first = Some(plan);
        self.submit(change, "hold")?;
        self.law = "hold";
        Ok("holding where the arm is".to_string())
    }

    fn stop_arm(&mut self) -> Result<String, RequestError> {
        if matches!(
            self.shared.state(),
            ServiceState::Stopping | ServiceState::Faulted
        ) {
            return Ok(format!("already stopped ({} latched)", self.shared.fault()));
        }
        self.submit(Change::bare(ChangeKind::Stop), "stop")?;
        Ok("operator stop: holding, then braking (latched until rearm)".to_string())
    }

    fn rearm(&mut self) -> Result<String, RequestError> {
        let s = &self.shared;
        let state = s.state();
        if state != ServiceState::Faulted {
            let why = match state {
                ServiceState::Stopping => "the controlled stop is still under way",
                _ => "nothing is latched",
            };
            return Err(self.wrong_state("rearm", why));
        }
        if !s.plant_alive.load(Ordering::Relaxed) {
            return Err(self.wrong_state("rearm", "the plant's process is not alive"));
        }
        let now = MonotonicClock.now_ns();
        let fresh = s.last_fresh_ns.load(Ordering::Relaxed);
        if fresh == 0 || now.saturating_sub(fresh) > REARM_FRESH_NS {
            return Err(self.wrong_state(
                "rearm",
                "no fresh sensor frame in the last 50 ms (the sensor fault's cause is not gone)",
            ));
        }
        // At rest: the encoders moved less than REST_MOVE_RAD over REST_WINDOW (the rate
        // estimate is frozen while a fault latches; the angles are not).
        let (q0, _) = s.pose();
        std::thread::sleep(REST_WINDOW);
        let (q, _) = s.pose();
        if (0..2).any(|i| (q[i] - q0[i]).abs() > REST_MOVE_RAD) {
            return Err(self.wrong_state(
                "rearm",
                &format!(
                    "the arm is not at rest: it moved ({:.4}, {:.4}) rad in {} ms (at most {REST_MOVE_RAD} rad)",
                    q[0] - q0[0],
                    q[1] - q0[1],
                    REST_WINDOW.as_millis()
                ),
            ));
        }
        let lim = &self.preparer.limits();
        if let (Some(lo), Some(hi)) = (lim.q_min, lim.q_max) {
            if (0..2).any(|i| q[i] < lo[i] || q[i] > hi[i]) {
                return Err(self.wrong_state(
                    "rearm",
                    "the arm is outside the joint limits (the limit's cause is not gone)",
                ));
            }
        }
        let last_miss = s.last_miss_ns.load(Ordering::Relaxed);
        if s.fault() == "deadline_fault"
            && last_miss != 0
            && now.saturating_sub(last_miss) < REARM_QUIET_NS
        {
            return Err(self.wrong_state(
                "rearm",
                "a release was missed in the last second (the deadline fault's cause is not gone)",
            ));
        }
        let fault = s.fault();
        let plan = self.preparer.hold_plan(None)?;
        let mut change = Change::bare(ChangeKind::Rearm);
        change.first = Some(plan);
        self.submit(change, "rearm")?;
        self.law = "hold";
        Ok(format!("re-armed after {fault}: holding where the arm is"))
    }

    /// Hands `change` to the loop and waits until it took it.
    fn submit(&mut self, change: Change, request: &'static str) -> Result<(), RequestError> {
        let before = self.shared.applied.load(Ordering::Acquire);
        if self.inbox.push(change).is_err() {
            return Err(self.wrong_state(request, "another change is still on its way to the loop"));
        }
        let waited = std::time::Instant::now();
        while self.shared.applied.load(Ordering::Acquire) == before {
            if waited.elapsed() > Duration::from_millis(TAKE_TIMEOUT_MS) || self.stop.is_raised() {
                return Err(RequestError::NotTaken {
                    ms: TAKE_TIMEOUT_MS,
                });
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        while self.retired.pop().is_ok() {}
        if !self.shared.last_applied_ok.load(Ordering::Relaxed) {
            return Err(self.wrong_state(
                request,
                &format!(
                    "fault {} latched before the loop took it",
                    self.shared.fault()
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_from_afar_is_an_event_naming_who_asked_and_a_local_one_is_not() {
        let mut r = ControlRequest::new(RequestKind::Stop);
        assert!(
            remote_event(&r).is_none(),
            "a local request is no remote event"
        );
        r.origin = Text::new("cn=op1 via zenoh (says root@hostb)");
        let f = remote_event(&r).expect("a remote request is an event");
        assert_eq!(f.source.or_empty(), "remote");
        assert_eq!(f.kind.or_empty(), "remote_request");
        assert_eq!(
            f.reason.or_empty(),
            "stop from cn=op1 via zenoh (says root@hostb)"
        );
    }
}
