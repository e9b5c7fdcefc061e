//! A control law defined here, outside the law modules, runs through the real
//! `ControllerCycle`; the safe stop follows the stop policy the law declares: hold-then-brake
//! holds (through the law's `hold_at`) for `hold_before_brake_s`, then brakes;
//! brake-at-once brakes on the first faulted cycle. A law that errs makes the same stop.

use arm_model::Vec2;
use armloop_rt::EventLog;
use controller::laws::{
    Command, ControlLaw, Demand, LawContext, LawError, Measurement, StopPolicy,
};
use controller::trajectory::Reference;
use controller::ControllerCycle;
use ipc_types::{command_flags, SensorFrame};
use scenarios::Scenario;

/// A joint spring toward a fixed pose: tau = k (q0 − q) − d q', whatever the reference.
#[derive(Debug)]
struct Spring {
    policy: StopPolicy,
    q0: Vec2,
    steps: u64,
    holds: u64,
}

impl ControlLaw for Spring {
    fn name(&self) -> &'static str {
        "test_spring"
    }

    fn stop_policy(&self) -> StopPolicy {
        self.policy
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
        self.steps += 1;
        Ok(Command {
            demand: Demand::JointTorque((self.q0 - m.q) * 0.5 - m.dq * 0.01),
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
        self.holds += 1;
        Ok(Command {
            demand: Demand::JointTorque((q_hold - m.q) * 0.5 + Vec2::new(0.25, 0.0)),
            pointer: Vec2::zeros(),
            q_ref: q_hold,
            x_ref: Vec2::zeros(),
        })
    }

    fn reset(&mut self) {
        self.steps = 0;
        self.holds = 0;
    }
}

fn scenario() -> Scenario {
    let mut s = Scenario::builtin("default").unwrap();
    // The test's plant stands still: no tracking limit here.
    s.safety.limits = Default::default();
    s
}

/// Runs `policy` for 100 clean cycles, stops the arm (a fault that leaves the sensors
/// trustworthy), and returns every output after the stop.
fn run(policy: StopPolicy) -> (Vec<controller::CycleOutput>, f64) {
    let s = scenario();
    let q0 = Vec2::new(s.plant.initial_q[0], s.plant.initial_q[1]);
    let law = Spring {
        policy,
        q0,
        steps: 0,
        holds: 0,
    };
    let mut c = ControllerCycle::with_law(&s, Box::new(law));
    assert_eq!(c.law_name(), "test_spring");
    assert_eq!(c.law().stop_policy(), policy);
    let mut ev = EventLog::with_capacity(64);
    let period = s.timing.period_ns();
    let mut frame = SensorFrame::zeroed();
    frame.q = s.plant.initial_q;
    let mut after = Vec::new();
    let cycles = 100 + (s.safety.hold_before_brake_s * 1e9 / period as f64) as u64 + 20;
    for k in 0..cycles {
        frame.header.sequence = k + 1;
        frame.header.sample_time_ns = 1_000_000_000 + k * period;
        let now = frame.header.sample_time_ns + 1000;
        if k == 100 {
            c.operator_stop(now, &mut ev);
        }
        let out = c.step(k as f64 * period as f64 * 1e-9, now, Some(&frame), &mut ev);
        if k < 100 {
            assert_eq!(out.flags, command_flags::ENABLE, "cycle {k}");
        } else {
            after.push(out);
        }
    }
    assert_eq!(c.fault(), Some("operator_stop"));
    (after, s.safety.hold_before_brake_s)
}

#[test]
fn hold_then_brake_holds_through_the_law_for_the_hold_time_then_brakes() {
    let (after, hold_s) = run(StopPolicy::HoldThenBrake);
    let held = after
        .iter()
        .take_while(|o| o.flags & command_flags::BRAKE == 0)
        .count();
    let expected = (hold_s * 1e3).round() as usize;
    assert!(
        held.abs_diff(expected) <= 1,
        "held {held} cycles, expected {expected} (hold_before_brake_s = {hold_s})"
    );
    // The hold is the law's hold_at (its bias torque shows), enabled, at the pose of the stop.
    assert!(after[..held]
        .iter()
        .all(|o| o.flags == command_flags::ENABLE && (o.tau[0] - 0.25).abs() < 1e-12));
    assert!(after[held..]
        .iter()
        .all(|o| o.flags & command_flags::BRAKE != 0 && o.tau == Vec2::zeros()));
}

#[test]
fn brake_at_once_brakes_on_the_first_faulted_cycle() {
    let (after, _) = run(StopPolicy::BrakeAtOnce);
    assert!(!after.is_empty());
    assert!(after
        .iter()
        .all(|o| o.flags & command_flags::BRAKE != 0 && o.tau == Vec2::zeros()));
}

/// A law whose reference leaves the workspace at cycle 100: from then on it cannot step.
#[derive(Debug)]
struct FailsAt {
    at: u64,
    steps: u64,
}

impl ControlLaw for FailsAt {
    fn name(&self) -> &'static str {
        "test_fails_at"
    }

    fn tracks_reference(&self) -> bool {
        false
    }

    fn step(
        &mut self,
        m: &Measurement,
        reference: Option<&Reference>,
        _dt: f64,
        _ctx: &mut LawContext<'_>,
    ) -> Result<Command, LawError> {
        self.steps += 1;
        // The hold's joint reference (from hold_at's default) is always reachable.
        let hold = matches!(reference, Some(Reference::Joint(_)));
        if self.steps > self.at && !hold {
            return Err(LawError::NoReference);
        }
        Ok(Command {
            demand: Demand::JointTorque(Vec2::new(0.125, 0.0)),
            pointer: Vec2::zeros(),
            q_ref: m.q,
            x_ref: Vec2::zeros(),
        })
    }

    fn reset(&mut self) {
        self.steps = 0;
    }
}

#[test]
fn a_law_error_makes_the_controlled_stop_hold_then_brake() {
    let s = scenario();
    let mut c = ControllerCycle::with_law(&s, Box::new(FailsAt { at: 100, steps: 0 }));
    let mut ev = EventLog::with_capacity(64);
    let period = s.timing.period_ns();
    let mut frame = SensorFrame::zeroed();
    frame.q = s.plant.initial_q;
    let hold_cycles = (s.safety.hold_before_brake_s * 1e9 / period as f64).round() as usize;
    let mut flags = Vec::new();
    for k in 0..100 + hold_cycles as u64 + 20 {
        frame.header.sequence = k + 1;
        frame.header.sample_time_ns = 1_000_000_000 + k * period;
        let now = frame.header.sample_time_ns + 1000;
        let out = c.step(k as f64 * period as f64 * 1e-9, now, Some(&frame), &mut ev);
        if k >= 100 {
            flags.push(out.flags);
        }
    }
    assert_eq!(c.fault(), Some("reference_unreachable"));
    let kinds: Vec<&str> = ev.events().iter().map(|e| e.kind.as_str()).collect();
    assert_eq!(
        kinds.first(),
        Some(&"reference_unreachable"),
        "the event names the fault the cycle latched: {kinds:?}"
    );
    let held = flags
        .iter()
        .take_while(|f| **f == command_flags::ENABLE)
        .count();
    assert!(
        held.abs_diff(hold_cycles) <= 1,
        "held {held} cycles after the law failed, expected {hold_cycles}"
    );
    assert!(flags[held..].iter().all(|f| f & command_flags::BRAKE != 0));
}
