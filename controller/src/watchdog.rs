//! The safety watchdog every control law passes through: it combines the sensor watchdog
//! (stale, missing, old, invalid frames, a plant-side brake, the plant's death), deadline
//! compliance, scenario limits, the operator's stop and the dead-man's handle, and tells the
//! cycle whether it may move (`Run`), must hold where it is (`Hold`), must make its controlled
//! stop (`Stop`, latched) or must brake (`Brake`, latched).

use crate::deadline::{DeadlinePolicy, DeadlineWatch};
use crate::laws::Demand;
use crate::limits::{LimitWatch, Limits};
use crate::safety::{SensorVerdict, SensorWatchdog};
use arm_model::Vec2;
use armloop_rt::{Event, EventLog, EventSource, Fault, GuidanceEvent};
use ipc_types::{sensor_status, SensorFrame};

/// The dead-man's handle and the user-force band (000 eq. (2)'s F_u,min; the alarm limit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandleLimits {
    /// Below this |F_u| (N) there is no motion (000 §3: "no motion without the user").
    pub f_u_min: f64,
    /// Above this |F_u| (N) an alarm is raised and guided motion stops.
    pub f_u_alarm: f64,
}

/// Everything the watchdog is configured with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WatchdogConfig {
    pub sensor_stale_cycles: u32,
    pub invalid_frame_limit: u32,
    pub deadline: DeadlinePolicy,
    pub limits: Limits,
    /// `None` for rigs without a handle (the Micro-Box arm): motion needs no hand.
    pub handle: Option<HandleLimits>,
}

/// What the cycle may do now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Permission {
    /// Move: run the law on the reference.
    Run,
    /// No motion: freeze the reference where it is (desired velocity zero) and hold.
    Hold,
    /// A fault that leaves the sensors trustworthy is latched (an operator stop, a limit, a
    /// deadline budget): the controlled stop, i.e. the law's hold on the fresh frames the
    /// sensor watchdog still validates, then the brake. Never `Run` or `Hold` again.
    Stop,
    /// Latched fault of the sensors: brake (zero torque, BRAKE flag) at once, until the
    /// process is re-armed.
    Brake,
}

/// Why the handle holds the arm (edge-triggered events).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum HandleState {
    Ok,
    Released,
    BelowMin,
    OverMax,
}

/// What the limits are checked against after the law ran.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawCheck {
    /// Measured joint angles (rad).
    pub q: Vec2,
    /// Estimated joint velocities (rad/s).
    pub dq: Vec2,
    /// What the law asks the actuators for.
    pub demand: Demand,
    /// The tip reference the law commanded (m): it must rest while the handle holds.
    pub x_ref: Vec2,
    /// |x_ref − x| (m).
    pub tracking_error_m: f64,
}

/// How far a law's tip reference may drift while the handle holds (m): numerical noise of
/// re-evaluating the same reference point, nothing a motion could hide in.
const HELD_REFERENCE_TOLERANCE_M: f64 = 1e-9;

/// The watchdog.
#[derive(Debug, Clone)]
pub struct Watchdog {
    sensor: SensorWatchdog,
    /// The operator's stop, latched here and not in the sensor watchdog, which must go on
    /// judging frames during the hold it starts.
    operator_stop: bool,
    deadline: DeadlineWatch,
    limits: LimitWatch,
    handle: Option<HandleLimits>,
    handle_state: HandleState,
    /// Whether the watchdog reports the handle's transitions (false when the law does).
    handle_events: bool,
    /// The tip reference of the last cycle that passed the checks (m): where a hold on the
    /// handle must keep it.
    last_x_ref: Option<Vec2>,
}

const SOURCE: EventSource = EventSource::Controller;

impl Watchdog {
    /// A watchdog with `c`.
    pub fn new(c: &WatchdogConfig) -> Self {
        Self {
            sensor: SensorWatchdog::new(c.sensor_stale_cycles, c.invalid_frame_limit),
            operator_stop: false,
            deadline: DeadlineWatch::new(c.deadline),
            limits: LimitWatch::new(c.limits),
            handle: c.handle,
            handle_state: HandleState::Ok,
            handle_events: true,
            last_x_ref: None,
        }
    }

    /// The watchdog with its handle events on or off (off for a law that reports the handle's
    /// transitions itself); the hold on the handle is enforced either way.
    pub fn with_handle_events(mut self, on: bool) -> Self {
        self.handle_events = on;
        self
    }

    /// The sensor part (counts).
    pub fn sensor(&self) -> &SensorWatchdog {
        &self.sensor
    }

    /// Mutable sensor part (sequence observation, peer death).
    pub fn sensor_mut(&mut self) -> &mut SensorWatchdog {
        &mut self.sensor
    }

    /// The operator's stop: latched like any fault, but the sensors stay trustworthy, so the
    /// cycle makes its controlled stop ([`Permission::Stop`]) on the frames they still give.
    pub fn operator_stop(&mut self, now_ns: u64, events: &mut EventLog) {
        if !self.operator_stop {
            self.operator_stop = true;
            events.push(Event {
                t_ns: now_ns,
                source: SOURCE,
                kind: Fault::OperatorStop.into(),
                reason: "the operator stopped the arm (SIGUSR1)",
                value: 0.0,
            });
        }
    }

    /// A latched fault, if any: the sensors' first (they decide between the hold and the
    /// brake), then the deadline, the limits, the operator's stop.
    pub fn fault(&self) -> Option<Fault> {
        self.sensor
            .fault()
            .or(if self.deadline.fault() {
                Some(Fault::DeadlineFault)
            } else {
                None
            })
            .or(self.limits.fault().map(|_| Fault::LimitExceeded))
            .or(self.operator_stop.then_some(Fault::OperatorStop))
    }

    /// Takes the deadline outcome of the previous cycle (`skipped` releases before this one).
    pub fn on_deadline(&mut self, skipped: u64, missed: bool, now_ns: u64, events: &mut EventLog) {
        self.deadline.on_cycle(skipped, missed, now_ns, events);
    }

    fn handle_check(&mut self, f: &SensorFrame, now_ns: u64, events: &mut EventLog) -> bool {
        let Some(h) = self.handle else {
            return true;
        };
        let force = Vec2::new(f.handle_force[0], f.handle_force[1]).norm();
        let state = if !f.has(sensor_status::DEADMAN_CLOSED) {
            HandleState::Released
        } else if force > h.f_u_alarm {
            HandleState::OverMax
        } else if force < h.f_u_min {
            HandleState::BelowMin
        } else {
            HandleState::Ok
        };
        if state != self.handle_state {
            let event = match state {
                HandleState::Released => Some((
                    GuidanceEvent::DeadmanReleased,
                    "the handle's dead-man switch opened: holding",
                )),
                HandleState::BelowMin => {
                    Some((GuidanceEvent::ForceBelowMin, "|F_u| below F_u,min: holding"))
                }
                HandleState::OverMax => Some((
                    GuidanceEvent::ForceOverMax,
                    "ALARM: |F_u| above the maximum allowable force: guided motion stopped",
                )),
                HandleState::Ok => None,
            };
            if let (Some((kind, reason)), true) = (event, self.handle_events) {
                events.push(Event {
                    t_ns: now_ns,
                    source: SOURCE,
                    kind: kind.into(),
                    reason,
                    value: force,
                });
            }
            self.handle_state = state;
        }
        state == HandleState::Ok
    }

    /// Judges the newest frame (`None`: nothing new) before the law runs. The sensor
    /// watchdog judges every cycle, a latched fault or not: a fault of its own brakes
    /// (`Brake`); any other latched fault makes the controlled stop (`Stop`) on the frames it
    /// still accepts as fresh.
    pub fn before_law(
        &mut self,
        frame: Option<&SensorFrame>,
        last_used: Option<&SensorFrame>,
        now_ns: u64,
        events: &mut EventLog,
    ) -> (SensorVerdict, Permission) {
        let verdict = self.sensor.check(frame, now_ns, events);
        if verdict == SensorVerdict::Fault {
            return (SensorVerdict::Fault, Permission::Brake);
        }
        if self.fault().is_some() {
            return (verdict, Permission::Stop);
        }
        let Some(f) = (if verdict == SensorVerdict::Fresh {
            frame
        } else {
            last_used
        }) else {
            return (verdict, Permission::Hold);
        };
        if self.handle_check(f, now_ns, events) {
            (verdict, Permission::Run)
        } else {
            (verdict, Permission::Hold)
        }
    }

    /// Checks the law's result against the limits, and while the handle holds, that the law
    /// keeps its tip reference where it was (every law, whether or not it watches the handle
    /// itself: a law that moves on is braked); returns the final permission.
    pub fn after_law(
        &mut self,
        permission: Permission,
        c: &LawCheck,
        now_ns: u64,
        events: &mut EventLog,
    ) -> Permission {
        if permission == Permission::Brake
            || self
                .limits
                .check_demand(c.q, c.dq, &c.demand, c.tracking_error_m, now_ns, events)
        {
            return Permission::Brake;
        }
        let handle_holds = permission == Permission::Hold && self.handle_state != HandleState::Ok;
        match self.last_x_ref {
            Some(held) if handle_holds => {
                let drift = (c.x_ref - held).norm();
                // NaN drift is a reference that is no number: not at rest either.
                if drift.is_nan() || drift > HELD_REFERENCE_TOLERANCE_M {
                    self.limits.latch(
                        "the law moved its tip reference while the handle holds the arm (m)",
                        drift,
                        now_ns,
                        events,
                    );
                    return Permission::Brake;
                }
            }
            _ => self.last_x_ref = Some(c.x_ref),
        }
        permission
    }
}
