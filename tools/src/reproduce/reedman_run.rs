//! One paper-000 scenario offline, controller and dual-worm rig in lockstep, with the plant's
//! truth beside every cycle: the very `ControllerCycle` of the controller daemon, the rig
//! behind the daemon's own driver tick (`hw_driver::DriverCore`), on the daemons' nominal
//! schedule and the scenario's trigger ([`Lockstep`]). Bit-for-bit repeatable (seeded noise).

use crate::error::ToolError;
use crate::simulate::{Lockstep, LockstepCycle};
use arm_model::{Arm, Vec2};
use armloop_rt::{EventLog, EventRecord};
use controller::ControllerCycle;
use plant_emulator::dual_worm::MotionTruth;
use scenarios::Scenario;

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
    let hw = plant_emulator::registry::worm_rig(scenario).map_err(run_err)?;
    let period_ns = scenario.timing.period_ns();
    let duration_s = controller::runtime::run_duration_s(scenario, &cycle);
    let total = (duration_s * 1e9 / period_ns as f64).round() as u64;
    let mut events = EventLog::with_capacity(4096);
    let arm = Arm::new(&scenario.arm);
    let mut samples = Vec::with_capacity(total as usize);
    let mut lockstep = Lockstep::new(hw, scenario, &mut cycle, &mut events)?;
    for k in 0..total {
        let LockstepCycle { out, t_s: t, .. } = lockstep.step(k)?;
        let frame = lockstep
            .port
            .frame
            .ok_or_else(|| run_err("the rig published no sensor frame"))?;
        let hw = lockstep.core.hardware();
        let truth = hw.arm().truth();
        let q_enc = Vec2::new(frame.q[0], frame.q[1]);
        let j = arm.jacobian(q_enc);
        let tau_meas = Vec2::new(frame.tau_act[0], frame.tau_act[1]);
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
            current: frame.motor_current,
        });
        if lockstep.port.cycle().fault().is_some() {
            break;
        }
    }
    let truth = lockstep.core.hardware().truth();
    drop(lockstep);
    Ok(RunResult {
        samples,
        truth,
        events: events.records(),
        fault: cycle.fault().map(str::to_string),
    })
}
