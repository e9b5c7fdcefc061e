//! Finding 8 on the plant's side, with the real plants of the registry behind the real
//! driver core: a command in a mode the plant does not take is refused and the plant goes on;
//! a command beyond the drive's own limit never reaches the physics beyond that limit.

use armloop_rt::SimulatedClock;
use hw_driver::{BrakeCause, CoreConfig, DriveState, DriverCore, Port, TickTime, T0_NS};
use ipc_types::{command_flags, CommandFrame, CommandMode, SensorFrame};
use plant_emulator::{registry, EmulatedPlant};
use scenarios::Scenario;
use std::collections::VecDeque;

#[derive(Default)]
struct Lockstep {
    frames: Vec<SensorFrame>,
    inbox: VecDeque<CommandFrame>,
}

impl Port for Lockstep {
    fn publish(&mut self, frame: &SensorFrame) {
        self.frames.push(*frame);
    }
    fn next_command(&mut self) -> Option<CommandFrame> {
        self.inbox.pop_front()
    }
}

type Core = DriverCore<Box<dyn EmulatedPlant>, SimulatedClock>;

fn core_for(name: &str) -> (Core, u64) {
    let s = Scenario::builtin(name).unwrap();
    let period_ns = s.timing.period_ns();
    let cfg = CoreConfig {
        period_ns,
        command_timeout_ns: 100 * period_ns,
        invalid_command_limit: hw_driver::INVALID_COMMAND_LIMIT,
        sender_pid: 1,
    };
    let core = DriverCore::start(
        registry::build(&s).unwrap(),
        SimulatedClock { now_ns: T0_NS },
        cfg,
    )
    .unwrap();
    (core, period_ns)
}

fn tick(c: &mut Core, port: &mut Lockstep, k: u64, period_ns: u64) {
    let release_ns = T0_NS + k * period_ns;
    c.clock_mut().now_ns = release_ns;
    c.tick(
        TickTime {
            release_ns,
            skipped: 0,
        },
        port,
    )
    .expect("the plant goes on");
}

/// A command answering the newest frame of `port`.
fn answer(port: &Lockstep, seq: u64, mode: CommandMode) -> CommandFrame {
    let last = port.frames.last().expect("a frame to answer");
    let mut f = CommandFrame::zeroed();
    f.header.sequence = seq;
    f.header.sender_pid = 42;
    f.header.sample_time_ns = last.header.sample_time_ns;
    f.header.echo_sequence = last.header.sequence;
    f.header.echo_sample_time_ns = last.header.sample_time_ns;
    f.mode = mode as u32;
    f.flags = command_flags::ENABLE;
    f
}

#[test]
fn f08_a_command_in_a_mode_the_rigid_arm_does_not_take_is_refused_and_the_plant_goes_on() {
    let (mut c, period) = core_for(scenarios::DEFAULT_SCENARIO);
    let mut port = Lockstep::default();
    tick(&mut c, &mut port, 0, period);
    let mut wrong = answer(&port, 1, CommandMode::MotorTorque);
    wrong.motor = [1.0; 4];
    port.inbox.push_back(wrong);
    for k in 1..=5 {
        tick(&mut c, &mut port, k, period);
    }
    assert_eq!(c.counters().refused_mode, 1);
    assert_eq!(
        c.guard().state(),
        DriveState::Braked(BrakeCause::InvalidCommands)
    );
    assert_eq!(
        port.frames.len(),
        6,
        "the plant kept sampling and publishing"
    );
    assert!(c.hardware().true_state().dq.norm() < 1e-12, "nothing moved");
}

#[test]
fn f08_a_joint_torque_beyond_the_rigid_arms_drive_limit_is_clamped_to_it() {
    let (mut c, period) = core_for(scenarios::DEFAULT_SCENARIO);
    let mut port = Lockstep::default();
    tick(&mut c, &mut port, 0, period);
    let mut big = answer(&port, 1, CommandMode::JointTorque);
    big.tau = [1.0e3, -1.0e3]; // valid on the wire (|tau| <= 1e4 N m), far beyond the drive
    port.inbox.push_back(big);
    tick(&mut c, &mut port, 1, period);
    tick(&mut c, &mut port, 2, period);
    let applied = port.frames[2].applied_tau;
    // The rigid arm's default drive limit (rigid_plant/config.rs, an ASSUMPTION) is 100 N m.
    assert!(
        applied[0].abs() <= 100.0 && applied[1].abs() <= 100.0,
        "the rigid arm applied {applied:?} N m: no plant-side actuator limit"
    );
    assert_eq!(
        applied,
        [100.0, -100.0],
        "clamped to the limit, not refused"
    );
}

#[test]
fn f08_a_motor_current_beyond_the_microbox_drives_limit_never_reaches_the_motors() {
    let (mut c, period) = core_for("microbox-method1");
    let mut port = Lockstep::default();
    tick(&mut c, &mut port, 0, period);
    let mut big = answer(&port, 1, CommandMode::MotorCurrent);
    big.motor = [500.0, -500.0, 0.0, 0.0]; // valid on the wire (|i| <= 1e3 A)
    port.inbox.push_back(big);
    for k in 1..=5 {
        tick(&mut c, &mut port, k, period);
    }
    // The scenario's drive limit is 2 A (`[plant.motors] current_limit_a`, an ASSUMPTION).
    for f in &port.frames {
        assert!(
            f.motor_current[0].abs() <= 2.0 + 1e-9 && f.motor_current[1].abs() <= 2.0 + 1e-9,
            "the motors drew {:?} A",
            f.motor_current
        );
    }
    // The reference itself was clamped to the drive's 3 A D/A full scale before `write`.
    assert!(c.counters().clamped_ticks > 0);
}
