//! Finding 5: the dead-man's handle is enforced by the watchdog for every law, from the one
//! `[safety.handle]`, and the worm motor torques a law commands are checked against a limit.

use arm_model::Vec2;
use armloop_rt::EventLog;
use controller::laws::{
    Command, ControlLaw, Demand, DemandKind, LawContext, LawError, Measurement, StopPolicy,
};
use controller::trajectory::Reference;
use controller::ControllerCycle;
use ipc_types::{command_flags, sensor_status, SensorFrame};
use scenarios::Scenario;

/// A frame `seq` at pose `q` with the handle closed or not and pushed with `force` (N).
fn frame(seq: u64, q: [f64; 2], closed: bool, force: [f64; 2]) -> SensorFrame {
    let mut f = SensorFrame::zeroed();
    f.header.sequence = seq;
    f.header.sample_time_ns = seq * 1_000_000;
    f.q = q;
    f.handle_force = force;
    if closed {
        f.status |= sensor_status::DEADMAN_CLOSED;
    }
    f
}

/// A law that declares it watches the handle but ignores it: its own reference walks on
/// every step, as a law with a forgotten handle check would.
#[derive(Debug)]
struct Careless {
    kind: DemandKind,
    q: Vec2,
}

impl ControlLaw for Careless {
    fn name(&self) -> &'static str {
        "test_careless"
    }
    fn demand_kind(&self) -> DemandKind {
        self.kind
    }
    fn stop_policy(&self) -> StopPolicy {
        StopPolicy::BrakeAtOnce
    }
    fn tracks_reference(&self) -> bool {
        false
    }
    fn watches_handle(&self) -> bool {
        true
    }
    fn step(
        &mut self,
        _m: &Measurement,
        _reference: Option<&Reference>,
        _dt: f64,
        _ctx: &mut LawContext<'_>,
    ) -> Result<Command, LawError> {
        self.q[0] += 1e-4;
        Ok(Command {
            demand: match self.kind {
                DemandKind::JointTorque => Demand::JointTorque(Vec2::new(0.1, 0.0)),
                DemandKind::MotorTorque => Demand::MotorTorque([0.5, 0.1, 0.0, 0.0]),
            },
            pointer: Vec2::zeros(),
            q_ref: self.q,
            // The tip reference walks with it (0.1 mm a step).
            x_ref: Vec2::new(0.2 + self.q[0], 0.1),
        })
    }
    fn reset(&mut self) {}
}

/// Built-in `reedman-pointer` with its limits on the tracking error off (the test's plant
/// does not follow).
fn reedman() -> Scenario {
    let mut s = Scenario::builtin("reedman-pointer").unwrap();
    s.safety.limits.tracking_error_max_m = None;
    s
}

#[test]
fn f05_reedman_law_over_the_alarm_force_never_commands_motion() {
    let s = reedman();
    let mut c = ControllerCycle::from_scenario(&s).unwrap();
    let arm = arm_model::Arm::new(&s.arm);
    let mut ev = EventLog::with_capacity(256);
    // An ideal arm that is where the law wants it; the gauges read the push, J^T F_u.
    let mut q = s.plant.initial_q;
    let pushed = |seq: u64, q: [f64; 2], force: Vec2| {
        let mut f = frame(seq, q, true, [force[0], force[1]]);
        let tau = arm.jacobian(Vec2::new(q[0], q[1])).transpose() * force;
        f.tau_act = [tau[0], tau[1]];
        f
    };
    // A 10 N push along the pointer for 2 s: the path advances (the law's own demand).
    let mut pointer = Vec2::zeros();
    let mut seq = 0;
    let mut start = None;
    let mut out = None;
    for _ in 0..2000 {
        seq += 1;
        let o = c.step(
            seq as f64 * 1e-3,
            seq * 1_000_000,
            Some(&pushed(seq, q, pointer * 10.0)),
            &mut ev,
        );
        start.get_or_insert(o.x_ref);
        pointer = Vec2::new(o.pointer[0], o.pointer[1]);
        q = [o.q_ref[0], o.q_ref[1]];
        out = Some(o);
    }
    let moving = out.unwrap();
    assert!(c.fault().is_none(), "{:?}", c.fault());
    assert!(
        (moving.x_ref - start.unwrap()).norm() > 5e-3,
        "the path must advance under a 10 N push: {:?} -> {:?}",
        start,
        moving.x_ref
    );
    // 35 N, over the 30 N alarm of [safety.handle]: no further motion of the demand.
    let mut x_ref = None;
    for k in 0..500 {
        seq += 1;
        let o = c.step(
            seq as f64 * 1e-3,
            seq * 1_000_000,
            Some(&pushed(seq, q, pointer * 35.0)),
            &mut ev,
        );
        q = [o.q_ref[0], o.q_ref[1]];
        let x0 = *x_ref.get_or_insert(o.x_ref);
        assert!(
            (o.x_ref - x0).norm() < 1e-12,
            "cycle {k} over the alarm force: the path moved {:.3e} m (it was at {:?} while pushed at 10 N)",
            (o.x_ref - x0).norm(),
            moving.x_ref
        );
    }
}

#[test]
fn f05_the_watchdog_holds_a_law_that_ignores_the_handle() {
    for kind in [DemandKind::JointTorque, DemandKind::MotorTorque] {
        let mut s = if kind == DemandKind::MotorTorque {
            reedman()
        } else {
            let mut s = Scenario::builtin("default").unwrap();
            s.safety.limits = Default::default();
            s.safety.handle = Some(scenarios::HandleConfig {
                f_u_min: 5.0,
                f_u_alarm: 30.0,
            });
            s
        };
        s.safety.limits.q_min = None;
        s.safety.limits.q_max = None;
        let law = Careless {
            kind,
            q: Vec2::new(s.plant.initial_q[0], s.plant.initial_q[1]),
        };
        let mut c = ControllerCycle::with_law(&s, Box::new(law));
        let mut ev = EventLog::with_capacity(64);
        let q = s.plant.initial_q;
        let mut first = None;
        for seq in 1..200u64 {
            // The dead-man switch is open: no law may move the arm.
            let o = c.step(
                seq as f64 * 1e-3,
                seq * 1_000_000,
                Some(&frame(seq, q, false, [0.0; 2])),
                &mut ev,
            );
            let x0 = *first.get_or_insert(o.x_ref);
            let enabled = o.flags & command_flags::BRAKE == 0;
            assert!(
                !(enabled && (o.x_ref - x0).norm() > 1e-9),
                "{kind:?}: cycle {seq} with the handle released commands a reference {:.3e} m away, not braked",
                (o.x_ref - x0).norm()
            );
        }
    }
}

#[test]
fn f05_a_motor_torque_over_its_limit_latches_limit_exceeded() {
    let s = reedman();
    #[derive(Debug)]
    struct Strong;
    impl ControlLaw for Strong {
        fn name(&self) -> &'static str {
            "test_strong"
        }
        fn demand_kind(&self) -> DemandKind {
            DemandKind::MotorTorque
        }
        fn stop_policy(&self) -> StopPolicy {
            StopPolicy::BrakeAtOnce // as a worm law: the stop is the brake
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
            Ok(Command {
                // 10 N m at a worm: beyond what the drive's current limit allows.
                demand: Demand::MotorTorque([10.0, 0.0, 0.0, 0.0]),
                pointer: Vec2::zeros(),
                q_ref: m.q,
                x_ref: Vec2::zeros(),
            })
        }
        fn reset(&mut self) {}
    }
    let mut c = ControllerCycle::with_law(&s, Box::new(Strong));
    let mut ev = EventLog::with_capacity(16);
    let f = frame(1, s.plant.initial_q, true, [0.0, 8.0]);
    let o = c.step(1e-3, 1_000_000, Some(&f), &mut ev);
    assert_eq!(
        c.fault(),
        Some("limit_exceeded"),
        "a 10 N m worm torque was commanded unchecked: {:?}",
        o.motor
    );
    assert_eq!(o.flags & command_flags::BRAKE, command_flags::BRAKE);
    assert_eq!(o.motor, [0.0; 4]);
}
