//! Finding 14: the rigid arm's brake is a holding torque the physics integrates against, so
//! `moved_while_braked_rad` (the plant's truth, from the integrated state) shows a brake that
//! does not hold: a brake too weak for the load, or one that lets go while the drive is braked.
//! Suresh's arm (001) hangs in gravity (9.8 m/s^2): with both links horizontal, gravity pulls
//! joint 1 with about 8 N m.

use armloop_rt::SimulatedClock;
use hw_driver::{CoreConfig, DriveState, DriverCore, Port, TickTime, T0_NS};
use ipc_types::{CommandFrame, SensorFrame};
use plant_emulator::{registry, EmulatedPlant};
use scenarios::Scenario;

struct Silent;

impl Port for Silent {
    fn publish(&mut self, _frame: &SensorFrame) {}
    fn next_command(&mut self) -> Option<CommandFrame> {
        None
    }
}

/// Suresh's arm with both links horizontal, `holding` (N m per joint) as its brake's holding
/// torque if given, held braked by the driver core (no command ever comes) for `seconds`:
/// the largest motion while braked (rad) and the final joint angles (rad).
fn braked_in_gravity(holding: Option<[f64; 2]>, seconds: f64) -> (f64, [f64; 2]) {
    let mut s = Scenario::builtin("suresh-pid").unwrap();
    s.plant.initial_q = [0.0, 0.0];
    s.plant.initial_dq = [0.0, 0.0];
    if let Some(h) = holding {
        s.plant.settings.insert(
            "brake_holding_torque_nm".to_string(),
            scenarios::toml::Value::Array(h.iter().map(|&t| t.into()).collect()),
        );
    }
    let period_ns = s.timing.period_ns();
    let plant: Box<dyn EmulatedPlant> = registry::build(&s).unwrap_or_else(|e| panic!("{e}"));
    let cfg = CoreConfig {
        period_ns,
        command_timeout_ns: 100 * period_ns,
        invalid_command_limit: 3,
        sender_pid: 1,
    };
    let mut core = DriverCore::start(plant, SimulatedClock { now_ns: T0_NS }, cfg).unwrap();
    let ticks = (seconds * 1e9 / period_ns as f64) as u64;
    for k in 0..=ticks {
        let release_ns = T0_NS + k * period_ns;
        core.clock_mut().now_ns = release_ns;
        core.tick(
            TickTime {
                release_ns,
                skipped: 0,
            },
            &mut Silent,
        )
        .unwrap();
    }
    assert_eq!(core.guard().state(), DriveState::WaitingForCommand);
    let q = core.hardware().true_state().q;
    (core.hardware().moved_while_braked_rad(), [q[0], q[1]])
}

#[test]
fn f14_a_brake_that_holds_keeps_the_arm_exactly_where_it_stopped() {
    let (moved, q) = braked_in_gravity(None, 1.0);
    assert_eq!(moved, 0.0, "the default brake let the arm move (q = {q:?})");
    assert_eq!(q, [0.0, 0.0]);
}

#[test]
fn f14_a_brake_too_weak_for_gravity_shows_as_motion_while_braked() {
    // 1 N m cannot hold the ~8 N m gravity puts on joint 1: the arm slides down.
    let (moved, q) = braked_in_gravity(Some([1.0, 1.0]), 0.5);
    assert!(
        moved > 0.1,
        "a brake that cannot hold reported {moved} rad of motion (q = {q:?})"
    );
    assert!(q[0] < -0.1, "joint 1 did not fall (q = {q:?})");
}

/// The worm-driven rig `name` with its motors cut for `seconds` while its virtual operator
/// pushes the handle: the drive travel with the motors cut (rad) and the largest handle force
/// seen (N).
fn worm_rig_unpowered(name: &str, seconds: f64) -> (f64, f64) {
    let s = Scenario::builtin(name).unwrap();
    let period_ns = s.timing.period_ns();
    let plant: Box<dyn EmulatedPlant> = registry::build(&s).unwrap_or_else(|e| panic!("{e}"));
    let cfg = CoreConfig {
        period_ns,
        command_timeout_ns: 100 * period_ns,
        invalid_command_limit: 3,
        sender_pid: 1,
    };
    let mut core = DriverCore::start(plant, SimulatedClock { now_ns: T0_NS }, cfg).unwrap();
    let mut port = Frames(0.0);
    for k in 0..=(seconds * 1e9 / period_ns as f64) as u64 {
        let release_ns = T0_NS + k * period_ns;
        core.clock_mut().now_ns = release_ns;
        core.tick(
            TickTime {
                release_ns,
                skipped: 0,
            },
            &mut port,
        )
        .unwrap();
    }
    (core.hardware().moved_while_braked_rad(), port.0)
}

/// Keeps the largest handle force the frames report.
struct Frames(f64);

impl Port for Frames {
    fn publish(&mut self, frame: &SensorFrame) {
        self.0 = self
            .0
            .max(frame.handle_force[0].hypot(frame.handle_force[1]));
    }
    fn next_command(&mut self) -> Option<CommandFrame> {
        None
    }
}

#[test]
fn f14_the_worm_rigs_measure_drive_travel_with_the_motors_cut_and_their_worms_hold() {
    for name in ["reedman-pointer", "reedman-single-worm"] {
        let (moved, force) = worm_rig_unpowered(name, 3.0);
        eprintln!("{name}: drive travel unpowered {moved} rad, handle force up to {force} N");
        assert!(force > 1.0, "{name}: the operator never pushed ({force} N)");
        assert_eq!(moved, 0.0, "{name}: the worms gave way with the motors cut");
    }
}
