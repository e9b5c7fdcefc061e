//! One paper-000 scenario offline, controller and dual-worm rig in lockstep, with the plant's
//! truth beside every cycle: the very `ControllerCycle` of the controller daemon, the rig
//! behind `hw_driver::Hardware` and `hw_driver::CommandGuard`, sensor frames built by
//! `hw_driver::sensor_frame`, on the daemons' nominal schedule (timer trigger: the command of
//! cycle k is applied from plant tick k+1). Bit-for-bit repeatable (seeded noise).

use crate::error::ToolError;
use arm_model::{Arm, Vec2};
use armloop_rt::{EventLog, EventRecord};
use controller::ControllerCycle;
use hw_driver::{sensor_frame, CommandGuard, Decision, Hardware};
use ipc_types::{CommandFrame, SensorFrame};
use plant_emulator::dual_worm::{DualWormEmulator, MotionTruth};
use scenarios::Scenario;

/// The plant's first tick (ns).
const T0_NS: u64 = 1_000_000_000;

/// One controller cycle with the truth beside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Desired tip P(s) (m).
    pub x_ref: Vec2,
    /// True tip (m).
    pub tip: Vec2,
    /// Tip from the encoders, what the controller believes (m).
    pub tip_encoders: Vec2,
    /// True handle force (N).
    pub force: Vec2,
    /// Force computed from the gauges, F = J^-T tau_act (000 Fig. 12; SEEDS-SPEC §1.2 (b)) (N).
    pub force_from_gauges: Vec2,
    /// The pointer published (unit vector or zero).
    pub pointer: Vec2,
    /// Dead-man switch closed.
    pub gripped: bool,
    /// Drive motion of each joint in this period (rad).
    pub drive_motion: [f64; 2],
    /// True link torques (N m).
    pub tau_act: Vec2,
    /// Motor torques commanded (N m): alpha1, beta1, alpha2, beta2.
    pub motor: [f64; 4],
    /// Armature currents measured (A).
    pub current: [f64; 4],
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Every cycle.
    pub samples: Vec<Sample>,
    /// The plant's counters.
    pub truth: MotionTruth,
    /// The controller's events.
    pub events: Vec<EventRecord>,
    /// A fault that latched, if any.
    pub fault: Option<String>,
}

fn run_err(e: impl std::fmt::Display) -> ToolError {
    ToolError::RunFailed(format!("reedman offline run: {e}"))
}

/// Runs `scenario` (a paper-000 scenario) offline for its duration.
pub fn run(scenario: &Scenario) -> Result<RunResult, ToolError> {
    let file = format!("scenario {}", scenario.name);
    scenario.validate(&file)?;
    let mut cycle: ControllerCycle = controller::runtime::check_scenario(scenario, &file)?;
    let mut hw = DualWormEmulator::from_scenario(scenario)
        .ok_or_else(|| run_err("the scenario's plant is not a worm-driven rig"))?;
    let period_ns = scenario.timing.period_ns();
    let duration_s = controller::runtime::run_duration_s(scenario, &cycle);
    let total = (duration_s * 1e9 / period_ns as f64).round() as u64;
    let phase_ns = (scenario.timing.controller_phase * period_ns as f64) as u64;
    let mut guard = CommandGuard::new(scenario.plant.command_timeout_ns(period_ns), 3);
    let mut plant_events = EventLog::with_capacity(1024);
    let mut events = EventLog::with_capacity(4096);
    let arm = Arm::new(&scenario.arm);
    let mut pending: Option<CommandFrame> = None;
    let mut command_sequence = 0u64;
    let mut samples = Vec::with_capacity(total as usize);
    hw.safe_stop();
    for k in 0..total {
        let tick_ns = T0_NS + k * period_ns;
        let reading = hw.read(tick_ns).map_err(run_err)?;
        let mut frame: SensorFrame =
            sensor_frame(&reading, guard.state(), guard.consecutive_invalid());
        frame.header.sequence = k + 1;
        frame.header.sample_time_ns = tick_ns;
        frame.header.publish_time_ns = tick_ns;
        // Timer trigger: the command of cycle k-1 arrived before this tick.
        if let Some(cmd) = pending.take() {
            guard.on_command(&cmd, tick_ns, &mut plant_events);
        }
        match guard.decide(tick_ns, &mut plant_events) {
            Decision::Apply(a) => hw.write(&a, tick_ns).map_err(run_err)?,
            Decision::Brake => hw.safe_stop(),
        }
        let release_ns = tick_ns + phase_ns;
        cycle.observe_sequence(frame.header.sequence);
        let t = k as f64 * period_ns as f64 * 1e-9;
        let out = cycle.step(t, release_ns, Some(&frame), &mut events);
        command_sequence += 1;
        let mut cmd = out.command(command_sequence, release_ns);
        cmd.header.publish_time_ns = release_ns;
        pending = Some(cmd);

        let truth = hw.arm().truth();
        let q_enc = Vec2::new(reading.q[0], reading.q[1]);
        let j = arm.jacobian(q_enc);
        let tau_meas = Vec2::new(reading.tau_act[0], reading.tau_act[1]);
        let force_from_gauges = j
            .transpose()
            .try_inverse()
            .map(|m| m * tau_meas)
            .unwrap_or_else(Vec2::zeros);
        let handle = hw.handle();
        samples.push(Sample {
            t,
            x_ref: out.x_ref,
            tip: truth.tip,
            tip_encoders: arm.forward(q_enc),
            force: handle.force,
            force_from_gauges,
            pointer: Vec2::new(out.pointer[0], out.pointer[1]),
            gripped: handle.gripped,
            drive_motion: hw.last_drive_motion(),
            tau_act: truth.tau_act,
            motor: out.motor,
            current: reading.motor_current,
        });
        if cycle.fault().is_some() {
            break;
        }
    }
    Ok(RunResult {
        samples,
        truth: hw.truth(),
        events: events.records(),
        fault: cycle.fault().map(str::to_string),
    })
}
