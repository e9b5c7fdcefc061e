//! A controller cycle on a scripted sensor stream, for the safe-stop regression tests (issue
//! 10, findings 1-4): a joint-spring law whose hold is known in closed form, so a test can
//! tell which frame the hold computed from, and the three faults that leave the sensors
//! trustworthy (an operator stop, a limit, a deadline budget) latched on demand.

#![allow(dead_code)]

use arm_model::Vec2;
use armloop_rt::EventLog;
use controller::laws::{
    Command, ControlLaw, Demand, LawContext, LawError, Measurement, StopPolicy,
};
use controller::trajectory::Reference;
use controller::{ControllerCycle, CycleOutput};
use ipc_types::{command_flags, sensor_status, SensorFrame};
use scenarios::Scenario;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// The spring's stiffness (N m/rad) and the hold's bias torque on joint 1 (N m): the hold's
/// torque is `K (q_hold − q) + (BIAS, 0)`, so it shows both the q it used and that it is the
/// hold (the running law has no bias).
pub const K: f64 = 0.5;
pub const BIAS: f64 = 0.25;

/// How often the law was stepped and asked to hold.
#[derive(Debug, Default)]
pub struct Calls {
    pub steps: AtomicU64,
    pub holds: AtomicU64,
}

/// A joint spring toward `q0` (running) and toward `q_hold` plus a bias (holding).
#[derive(Debug)]
pub struct Spring {
    q0: Vec2,
    calls: Arc<Calls>,
}

impl ControlLaw for Spring {
    fn name(&self) -> &'static str {
        "test_spring"
    }

    fn stop_policy(&self) -> StopPolicy {
        StopPolicy::HoldThenBrake
    }

    fn tracks_reference(&self) -> bool {
        false
    }

    fn step(
        &mut self,
        m: &Measurement,
        _reference: Option<&Reference>,
        _dt: f64,
        _ctx: &mut LawContext<'_>,
    ) -> Result<Command, LawError> {
        self.calls.steps.fetch_add(1, Ordering::Relaxed);
        Ok(Command {
            demand: Demand::JointTorque((self.q0 - m.q) * K),
            pointer: Vec2::zeros(),
            q_ref: self.q0,
            x_ref: Vec2::zeros(),
        })
    }

    fn hold_at(
        &mut self,
        m: &Measurement,
        q_hold: Vec2,
        _dt: f64,
        _ctx: &mut LawContext<'_>,
    ) -> Result<Command, LawError> {
        self.calls.holds.fetch_add(1, Ordering::Relaxed);
        Ok(Command {
            demand: Demand::JointTorque(hold_torque(q_hold, m.q)),
            pointer: Vec2::zeros(),
            q_ref: q_hold,
            x_ref: Vec2::zeros(),
        })
    }

    fn reset(&mut self) {}
}

/// What the spring's hold commands at `q` when holding `q_hold`.
pub fn hold_torque(q_hold: Vec2, q: Vec2) -> Vec2 {
    (q_hold - q) * K + Vec2::new(BIAS, 0.0)
}

/// A fault that leaves the sensors trustworthy: the cycle holds before it brakes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cause {
    OperatorStop,
    LimitExceeded,
    DeadlineFault,
}

impl Cause {
    pub const ALL: [Cause; 3] = [Self::OperatorStop, Self::LimitExceeded, Self::DeadlineFault];
}

/// How far past `q0` the joint-angle limit lies (rad), and the pose that trips it.
pub const Q_LIMIT_MARGIN: f64 = 0.1;

/// The hold time of the rig (s): long enough that no test reaches its end.
pub const HOLD_S: f64 = 3.0;

/// The cycle, its events and the sensor stream it is fed.
pub struct Rig {
    pub c: ControllerCycle,
    pub ev: EventLog,
    pub calls: Arc<Calls>,
    pub q0: Vec2,
    pub period_ns: u64,
    /// Cycles run.
    pub k: u64,
    /// Sequence number of the last frame sent.
    pub seq: u64,
}

const T0_NS: u64 = 1_000_000_000;

impl Rig {
    /// The default scenario's timing with the spring law, a joint-angle limit
    /// [`Q_LIMIT_MARGIN`] above the start pose (no other limit: the test's plant does not
    /// move), and a hold of [`HOLD_S`].
    pub fn new() -> Self {
        Self::build(None)
    }

    /// [`Rig::new`] with a torque limit (N m).
    pub fn with_tau_max(tau_max: [f64; 2]) -> Self {
        Self::build(Some(tau_max))
    }

    fn build(tau_max: Option<[f64; 2]>) -> Self {
        let mut s = Scenario::builtin("default").unwrap();
        let q0 = Vec2::new(s.plant.initial_q[0], s.plant.initial_q[1]);
        s.safety.limits = Default::default();
        s.safety.limits.q_max = Some([q0[0] + Q_LIMIT_MARGIN, q0[1] + Q_LIMIT_MARGIN]);
        s.safety.limits.tau_max = tau_max;
        s.safety.hold_before_brake_s = HOLD_S;
        let calls = Arc::new(Calls::default());
        let law = Spring {
            q0,
            calls: calls.clone(),
        };
        Self {
            c: ControllerCycle::with_law(&s, Box::new(law)),
            ev: EventLog::with_capacity(4096),
            calls,
            q0,
            period_ns: s.timing.period_ns(),
            k: 0,
            seq: 0,
        }
    }

    /// CLOCK_MONOTONIC time of the current cycle (ns): its sample time plus 1 µs.
    pub fn now(&self) -> u64 {
        self.sample_ns() + 1_000
    }

    /// When the plant sampled the current cycle's frame (ns).
    pub fn sample_ns(&self) -> u64 {
        T0_NS + self.k * self.period_ns
    }

    /// The next frame (next sequence number, sampled this cycle) at pose `q`.
    pub fn next_frame(&mut self, q: Vec2) -> SensorFrame {
        self.seq += 1;
        let mut f = SensorFrame::zeroed();
        f.header.sequence = self.seq;
        f.header.sample_time_ns = self.sample_ns();
        f.q = [q[0], q[1]];
        f
    }

    /// One cycle on `frame` (`None`: nothing new arrived), as the daemon's loop runs it.
    pub fn step(&mut self, frame: Option<SensorFrame>) -> CycleOutput {
        if let Some(f) = frame.as_ref() {
            self.c.observe_sequence(f.header.sequence);
        }
        let t_s = self.k as f64 * self.period_ns as f64 * 1e-9;
        let now = self.now();
        let out = self.c.step(t_s, now, frame.as_ref(), &mut self.ev);
        self.k += 1;
        out
    }

    /// One cycle on a new valid frame at pose `q`.
    pub fn fresh(&mut self, q: Vec2) -> CycleOutput {
        let f = self.next_frame(q);
        self.step(Some(f))
    }

    /// `n` clean cycles at the start pose, every one enabled.
    pub fn run_clean(&mut self, n: u64) {
        for i in 0..n {
            let out = self.fresh(self.q0);
            assert_eq!(out.flags, command_flags::ENABLE, "clean cycle {i}: {out:?}");
        }
    }

    /// Latches `cause` and runs the cycle that first sees it on a fresh frame; returns the
    /// pose the hold holds (that frame's).
    pub fn latch(&mut self, cause: Cause) -> Vec2 {
        let q = match cause {
            Cause::OperatorStop => {
                let now = self.now();
                self.c.operator_stop(now, &mut self.ev);
                self.q0
            }
            Cause::LimitExceeded => self.q0 + Vec2::new(Q_LIMIT_MARGIN * 1.5, 0.0),
            Cause::DeadlineFault => {
                let now = self.now();
                for _ in 0..100_000 {
                    if self.c.latched().is_some() {
                        break;
                    }
                    self.c.on_deadline(0, true, now, &mut self.ev);
                }
                self.q0
            }
        };
        let out = self.fresh(q);
        let want = match cause {
            Cause::OperatorStop => "operator_stop",
            Cause::LimitExceeded => "limit_exceeded",
            Cause::DeadlineFault => "deadline_fault",
        };
        assert_eq!(self.c.fault(), Some(want), "{cause:?} did not latch");
        assert_eq!(
            out.flags,
            command_flags::ENABLE,
            "{cause:?}: the controlled stop did not start with a hold: {out:?}"
        );
        q
    }

    /// True if an event of `kind` was logged at the current cycle's time (this cycle).
    pub fn event_now(&self, kind: &str) -> bool {
        let now = self.now();
        self.ev
            .events()
            .iter()
            .any(|e| e.kind == kind && e.t_ns == now)
    }

    /// True if any event of `kind` was logged.
    pub fn logged(&self, kind: &str) -> bool {
        self.ev.events().iter().any(|e| e.kind == kind)
    }
}

/// A frame from a plant whose drive latched a brake of its own.
pub fn plant_braked(mut f: SensorFrame) -> SensorFrame {
    f.status |= sensor_status::BRAKED | sensor_status::COMMAND_STALE;
    f
}

/// True if `out` is a brake: BRAKE, no ENABLE, zero torque.
pub fn is_brake(out: &CycleOutput) -> bool {
    out.flags & command_flags::BRAKE != 0
        && out.flags & command_flags::ENABLE == 0
        && out.tau == Vec2::zeros()
}
