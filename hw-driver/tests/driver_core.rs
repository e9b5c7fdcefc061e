//! The one driver tick on the mock backend and a simulated clock: what a frame carries, how
//! commands are taken, refused or timed out, how hardware errors of each severity are handled,
//! and that a panic still brakes.

use armloop_rt::SimulatedClock;
use hw_driver::mock::{MockHardware, MockProbe};
use hw_driver::{
    BrakeCause, CoreConfig, DriveState, DriverCore, Port, Severity, TickTime,
    INVALID_COMMAND_LIMIT, T0_NS,
};
use ipc_types::{command_flags, sensor_status, CommandFrame, CommandMode, SensorFrame};
use std::collections::VecDeque;
use std::sync::Arc;

const T: u64 = 1_000_000;

#[derive(Default)]
struct TestPort {
    frames: Vec<SensorFrame>,
    inbox: VecDeque<CommandFrame>,
    panic_on_publish: bool,
    /// The controller process watched, and the processes that have exited.
    watched: u32,
    dead: Vec<u32>,
}

impl Port for TestPort {
    fn new_controller(&mut self, pid: u32) {
        self.watched = pid;
    }
    fn peer_died(&mut self) -> bool {
        self.dead.contains(&self.watched)
    }
    fn publish(&mut self, frame: &SensorFrame) {
        assert!(!self.panic_on_publish, "deliberate panic inside the tick");
        self.frames.push(*frame);
    }
    fn next_command(&mut self) -> Option<CommandFrame> {
        self.inbox.pop_front()
    }
}

fn cfg() -> CoreConfig {
    CoreConfig {
        period_ns: T,
        command_timeout_ns: 3 * T,
        invalid_command_limit: INVALID_COMMAND_LIMIT,
        sender_pid: 7,
    }
}

type Core = DriverCore<MockHardware, SimulatedClock>;

/// A core started on `hw` with its first tick run: the core, the port, the mock's probe and
/// the first frame.
fn after_first_tick(hw: MockHardware) -> (Core, TestPort, Arc<MockProbe>, SensorFrame) {
    let probe = hw.probe();
    let mut c = core(hw);
    let mut port = TestPort::default();
    tick(&mut c, &mut port, 0).unwrap();
    let first = port.frames[0];
    (c, port, probe, first)
}

fn core(hw: MockHardware) -> Core {
    DriverCore::start(hw, SimulatedClock { now_ns: T0_NS }, cfg()).expect("the mock starts")
}

/// Tick `k`, with the clock at its release.
fn tick(
    c: &mut DriverCore<MockHardware, SimulatedClock>,
    port: &mut impl Port,
    k: u64,
) -> Result<hw_driver::TickReport, hw_driver::HwError> {
    let release_ns = T0_NS + k * T;
    c.clock_mut().now_ns = release_ns;
    c.tick(
        TickTime {
            release_ns,
            skipped: 0,
        },
        port,
    )
}

fn command(seq: u64, echo: &SensorFrame, mode: CommandMode) -> CommandFrame {
    let mut f = CommandFrame::zeroed();
    f.header.sequence = seq;
    f.header.sender_pid = 42;
    f.header.sample_time_ns = echo.header.sample_time_ns + T / 2;
    f.header.echo_sequence = echo.header.sequence;
    f.header.echo_sample_time_ns = echo.header.sample_time_ns;
    f.mode = mode as u32;
    f.flags = command_flags::ENABLE;
    f.tau = [0.5, -0.5];
    f
}

#[test]
fn a_frame_carries_sequence_sample_time_echo_round_trip_and_sensors_present() {
    let (mut c, mut port, probe, f1) = after_first_tick(MockHardware::new());
    assert_eq!(f1.header.sequence, 1);
    assert_eq!(f1.header.sample_time_ns, T0_NS);
    assert_eq!(f1.header.sender_pid, 7);
    assert!(f1.has(sensor_status::HAS_VELOCITY | sensor_status::WAITING_FOR_COMMAND));
    assert!(
        !f1.has(sensor_status::HAS_JOINT_TORQUE),
        "the mock has no gauges"
    );

    port.inbox
        .push_back(command(1, &f1, CommandMode::JointTorque));
    let done = tick(&mut c, &mut port, 1).unwrap();
    assert_eq!(done.commands, 1);
    assert_eq!(done.new_controller, Some(42));
    assert_eq!(
        done.round_trip_ns,
        Some(T),
        "received at tick 1, echoing tick 0"
    );
    assert_eq!(MockProbe::get(&probe.writes), 1);

    tick(&mut c, &mut port, 2).unwrap();
    let f3 = port.frames[2];
    assert_eq!(f3.header.echo_sequence, 1);
    assert_eq!(f3.header.echo_sample_time_ns, T0_NS + T / 2);
    assert_eq!(f3.round_trip_ns, T);
    assert_eq!(f3.status & sensor_status::BRAKED, 0, "running");
    assert!(f3.applied_tau[0] > 0.0);
}

#[test]
fn a_command_in_a_mode_the_plant_does_not_take_is_refused_and_brakes_without_ending() {
    let (mut c, mut port, probe, f1) = after_first_tick(MockHardware::new());
    port.inbox
        .push_back(command(1, &f1, CommandMode::MotorTorque));
    let done = tick(&mut c, &mut port, 1).expect("the plant goes on");
    assert_eq!(done.commands, 0);
    assert_eq!(
        c.guard().state(),
        DriveState::Braked(BrakeCause::InvalidCommands)
    );
    assert_eq!((c.guard().rejected, c.counters().refused_mode), (1, 1));
    assert_eq!(MockProbe::get(&probe.writes), 0, "nothing was applied");
    tick(&mut c, &mut port, 2).unwrap();
    assert!(port.frames[2].has(sensor_status::BRAKED | sensor_status::INVALID_COMMANDS));
    // A brake request in any mode is honoured, not refused.
    let mut stop = command(2, &f1, CommandMode::MotorTorque);
    stop.flags = command_flags::BRAKE;
    port.inbox.push_back(stop);
    tick(&mut c, &mut port, 3).unwrap();
    assert_eq!(c.counters().refused_mode, 1);
}

#[test]
fn a_stale_controller_brakes_after_the_timeout() {
    let (mut c, mut port, _, f1) = after_first_tick(MockHardware::new());
    port.inbox
        .push_back(command(1, &f1, CommandMode::JointTorque));
    tick(&mut c, &mut port, 1).unwrap();
    for k in 2..=4 {
        tick(&mut c, &mut port, k).unwrap();
        assert_eq!(c.guard().state(), DriveState::Running, "tick {k}");
    }
    tick(&mut c, &mut port, 5).unwrap();
    assert_eq!(
        c.guard().state(),
        DriveState::Braked(BrakeCause::CommandStale)
    );
    assert_eq!(c.counters().braked_ticks, 1);
}

#[test]
fn a_repeated_read_is_no_new_sample_and_publishes_nothing() {
    let mut c = core(MockHardware::new());
    let mut port = TestPort::default();
    tick(&mut c, &mut port, 0).unwrap();
    let done = tick(&mut c, &mut port, 0).unwrap();
    assert!(!done.published);
    assert_eq!((port.frames.len(), c.counters().no_sample_ticks), (1, 1));
}

#[test]
fn a_transient_error_is_counted_and_the_drive_goes_on() {
    let mut c = core(MockHardware::new().fail_reads(2, Severity::Transient));
    let mut port = TestPort::default();
    tick(&mut c, &mut port, 0).unwrap();
    for k in 1..4 {
        let done = tick(&mut c, &mut port, k).expect("transient errors do not end the driver");
        assert!(!done.published);
    }
    assert_eq!(c.counters().transient_errors, 3);
    assert_eq!(c.counters().ticks, 4);
    assert_eq!(c.events().events()[0].kind, "hardware_transient");
}

#[test]
fn a_fatal_error_safe_stops_and_ends() {
    let hw = MockHardware::new().fail_reads(2, Severity::Fatal);
    let probe = hw.probe();
    let mut c = core(hw);
    let mut port = TestPort::default();
    tick(&mut c, &mut port, 0).unwrap();
    let stops = MockProbe::get(&probe.safe_stops);
    assert!(tick(&mut c, &mut port, 1).is_err());
    assert!(MockProbe::get(&probe.safe_stops) > stops);
}

#[test]
fn a_panic_inside_the_tick_still_safe_stops_and_deactivates_the_hardware() {
    let hw = MockHardware::new();
    let probe = hw.probe();
    let result = std::panic::catch_unwind(move || {
        let mut c = core(hw);
        let mut port = TestPort {
            panic_on_publish: true,
            ..TestPort::default()
        };
        let _ = tick(&mut c, &mut port, 0);
    });
    assert!(result.is_err(), "the port panicked");
    assert_eq!(MockProbe::get(&probe.deactivates), 1);
    assert!(
        MockProbe::get(&probe.safe_stops) >= 2,
        "at start and on unwinding"
    );
}

#[test]
fn the_previous_controllers_death_is_not_taken_for_the_new_ones() {
    let (mut c, mut port, _, f1) = after_first_tick(MockHardware::new());
    port.inbox
        .push_back(command(1, &f1, CommandMode::JointTorque));
    tick(&mut c, &mut port, 1).unwrap();
    // Controller 42 dies: the drive brakes at once (latched).
    port.dead.push(42);
    tick(&mut c, &mut port, 2).unwrap();
    assert_eq!(
        c.guard().state(),
        DriveState::Braked(BrakeCause::CommandStale)
    );
    // Controller 43 re-arms with its first command: it runs, and 42's death stays 42's.
    let mut rearm = command(1, &f1, CommandMode::JointTorque);
    rearm.header.sender_pid = 43;
    rearm.flags |= command_flags::REARM;
    port.inbox.push_back(rearm);
    let done = tick(&mut c, &mut port, 3).unwrap();
    assert_eq!(done.new_controller, Some(43));
    assert_eq!(c.guard().state(), DriveState::Running);
    let kinds: Vec<&str> = c
        .events()
        .events()
        .iter()
        .map(|e| e.kind.as_str())
        .collect();
    assert_eq!(kinds, ["command_stale", "rearmed"]);
}

#[test]
fn f06_a_stop_the_controller_asked_for_stays_braked_for_any_enable_without_rearm() {
    let (mut c, mut port, _, f1) = after_first_tick(MockHardware::new());
    port.inbox
        .push_back(command(1, &f1, CommandMode::JointTorque));
    tick(&mut c, &mut port, 1).unwrap();
    let mut stop = command(2, &f1, CommandMode::JointTorque);
    stop.flags = command_flags::BRAKE;
    port.inbox.push_back(stop);
    tick(&mut c, &mut port, 2).unwrap();
    // The same controller, then a new one, send ENABLE without REARM.
    let last = *port.frames.last().unwrap();
    port.inbox
        .push_back(command(3, &last, CommandMode::JointTorque));
    tick(&mut c, &mut port, 3).unwrap();
    let last = *port.frames.last().unwrap();
    let mut other = command(1, &last, CommandMode::JointTorque);
    other.header.sender_pid = 43;
    port.inbox.push_back(other);
    tick(&mut c, &mut port, 4).unwrap();
    assert_eq!(
        c.guard().state(),
        DriveState::Braked(BrakeCause::StopRequested),
        "an ENABLE without REARM released the stop the controller asked for"
    );
    assert!(port.frames[4].has(sensor_status::BRAKED | sensor_status::STOP_REQUESTED));
    let last = *port.frames.last().unwrap();
    let mut rearm = command(2, &last, CommandMode::JointTorque);
    rearm.header.sender_pid = 43;
    rearm.flags |= command_flags::REARM;
    port.inbox.push_back(rearm);
    tick(&mut c, &mut port, 5).unwrap();
    assert_eq!(c.guard().state(), DriveState::Running);
}

/// A port whose peer watch is the daemons' real one ([`armloop_rt::PeerWatch`]).
struct WatchedPort {
    inbox: VecDeque<CommandFrame>,
    watch: armloop_rt::PeerWatch,
}

impl Port for WatchedPort {
    fn publish(&mut self, _frame: &SensorFrame) {}
    fn next_command(&mut self) -> Option<CommandFrame> {
        self.inbox.pop_front()
    }
    fn new_controller(&mut self, pid: u32) {
        self.watch.watch(pid);
    }
    fn peer_died(&mut self) -> bool {
        self.watch.is_dead()
    }
}

#[test]
fn f06_a_controllers_death_brakes_even_when_a_new_controllers_command_arrives_in_the_same_tick() {
    let mut first = std::process::Command::new("sleep")
        .arg("10")
        .spawn()
        .unwrap();
    let mut second = std::process::Command::new("sleep")
        .arg("10")
        .spawn()
        .unwrap();
    let mut c = core(MockHardware::new());
    let mut port = WatchedPort {
        inbox: VecDeque::new(),
        watch: armloop_rt::PeerWatch::start("test").unwrap(),
    };
    // Each command answers the sample of the tick before it.
    let cmd_from = |pid: u32, seq: u64| {
        let mut answered = SensorFrame::zeroed();
        answered.header.sequence = seq;
        answered.header.sample_time_ns = T0_NS + seq.saturating_sub(1) * T;
        let mut f = command(seq, &answered, CommandMode::JointTorque);
        f.header.sender_pid = pid;
        f
    };
    port.inbox.push_back(cmd_from(first.id(), 1));
    tick(&mut c, &mut port, 0).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(50));
    assert_eq!(c.guard().state(), DriveState::Running);
    // The first controller dies; the second one's command is taken in the same tick.
    first.kill().unwrap();
    first.wait().unwrap();
    let mut state = c.guard().state();
    for k in 1..=100u64 {
        port.inbox.push_back(cmd_from(second.id(), k));
        tick(&mut c, &mut port, k).unwrap();
        state = c.guard().state();
        if state != DriveState::Running {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    second.kill().unwrap();
    second.wait().unwrap();
    assert_eq!(
        state,
        DriveState::Braked(BrakeCause::CommandStale),
        "the first controller's death was never reported: the drive kept running for the second"
    );
}

#[test]
fn f04_a_command_computed_from_a_too_old_sample_is_not_applied_and_brakes_as_stale() {
    let (mut c, mut port, _, f1) = after_first_tick(MockHardware::new());
    port.inbox
        .push_back(command(1, &f1, CommandMode::JointTorque));
    tick(&mut c, &mut port, 1).unwrap();
    assert_eq!(c.guard().state(), DriveState::Running);
    // From now on the controller's sensor path is stuck: every command has a new sequence
    // number but answers the sample of tick 0, older each tick.
    for k in 2..=8u64 {
        let mut stuck = command(k, &f1, CommandMode::JointTorque);
        stuck.tau = [9.0, 9.0];
        port.inbox.push_back(stuck);
        tick(&mut c, &mut port, k).unwrap();
    }
    let applied: Vec<f64> = port.frames.iter().map(|f| f.applied_tau[0]).collect();
    assert!(
        applied.iter().all(|&t| t != 9.0),
        "a command answering a sample older than the command timeout was applied: {applied:?}"
    );
    assert_eq!(
        c.guard().state(),
        DriveState::Braked(BrakeCause::CommandStale),
        "commands answering a stuck sample kept the drive running"
    );
    assert!(c.guard().old_sample > 0);
}

#[test]
fn f08_an_actuation_beyond_the_drives_limit_is_clamped_to_it_and_counted() {
    let (mut c, mut port, _, f1) = after_first_tick(MockHardware::new());
    let mut big = command(1, &f1, CommandMode::JointTorque);
    big.tau = [5.0, -0.5];
    port.inbox.push_back(big);
    tick(&mut c, &mut port, 1).unwrap();
    tick(&mut c, &mut port, 2).unwrap();
    // The mock's drive rating is 1 N m per joint.
    assert_eq!(port.frames[2].applied_tau, [1.0, -0.5]);
    assert_eq!(c.counters().clamped_ticks, 2);
}
