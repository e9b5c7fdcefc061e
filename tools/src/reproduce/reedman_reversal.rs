//! The direction-reversal test of paper 000's backlash claim (Sec. 3 (c): "no backlash at
//! either of the worm/wheel interfaces"), on one joint: joint 1 swings to and fro
//! (q1_d = q1_0 + A (1 - cos wt)) while joint 2 holds, the user's push on joint 1 follows the
//! direction of motion (tau_1 = tau_0 sin wt, so it turns through zero at each reversal, as a
//! hand following the pointer does), link compliance off so only the drive shows. The same
//! emulated sensors, velocity estimator and unwinding law (000 eqs. (14)-(21)) as the guided
//! runs; the dual-worm joint against the single-worm baseline.

use crate::error::ToolError;
use arm_model::{Arm, Vec2};
use controller::laws::p000_guided::{JointDemand, JointMeasurement, ReedmanConfig, UnwindingLaw};
use controller::velocity::VelocityEstimator;
use plant_emulator::dual_worm::sensors::DualWormSensors;
use plant_emulator::dual_worm::{DriveKind, DualWormArm, HandleState};
use scenarios::{Scenario, TrajectoryConfig};
use serde::Serialize;

/// Swing amplitude A (rad): 0.01 rad is about 6 mm at the tip.
pub const AMPLITUDE_RAD: f64 = 0.01;
/// Swing period (s): peak joint speed 2 pi A / T = 0.008 rad/s, like the guided circle's.
pub const PERIOD_S: f64 = 8.0;
/// Peak user torque on joint 1 (N m) and the steady push on joint 2 (N m).
pub const USER_TORQUE_NM: [f64; 2] = [6.0, 2.0];
/// Reversals scored (at t = T/2, T, 3T/2), each within this half-window (s).
pub const WINDOW_S: f64 = 0.75;

/// One drive's reversal test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReversalResult {
    /// "dual_worm" or "single_worm".
    pub drive: &'static str,
    /// Peak |FK(q_d) - tip| within the reversal windows (m, true tip).
    pub peak_error_at_reversals_m: f64,
    /// Peak |q1_d - q1| (true link) within the windows (rad).
    pub peak_joint_error_rad: f64,
    /// Peak tip error away from the reversals (m), for scale.
    pub peak_error_elsewhere_m: f64,
    /// Reversals scored.
    pub reversals: u32,
}

/// Runs the test on `s`'s rig (its law settings, sensors, estimator), drive `kind`.
pub fn reversal(s: &Scenario, kind: DriveKind) -> Result<ReversalResult, ToolError> {
    let bad = |what: &str| ToolError::RunFailed(format!("reedman reversal test: {what}"));
    let rig = plant_emulator::dual_worm::rig_config(s)?;
    let mut plant = rig.dual_worm.ok_or_else(|| bad("no [plant.dual_worm]"))?;
    plant.link_compliance = false;
    let (c, _) = ReedmanConfig::from_scenario(s, &format!("scenario {}", s.name))?;
    let Some(TrajectoryConfig::GuidedCircle(path)) = &s.trajectory else {
        return Err(bad("no guided_circle trajectory"));
    };
    let arm_model = Arm::new(&s.arm);
    let q0 = arm_model
        .inverse(Vec2::new(path.center[0], path.center[1]), c.elbow)
        .map_err(|e| bad(&e.to_string()))?;
    let mut arm = DualWormArm::new(&s.arm, &plant, kind, [q0[0], q0[1]]);
    let mut sensors = DualWormSensors::new(&plant.sensors, rig.encoder_counts_per_rev);
    let mut law = UnwindingLaw::from_config(&c, kind == DriveKind::SingleWorm);
    let mut estimator = VelocityEstimator::new(&s.controller.velocity);
    let dt = s.timing.period_ns() as f64 * 1e-9;
    let w = std::f64::consts::TAU / PERIOD_S;
    let settle = 1.0;
    let total = settle + 1.5 * PERIOD_S + WINDOW_S;
    let steps = (total / dt).round() as u64;
    let mut r = ReversalResult {
        drive: match kind {
            DriveKind::DualWorm => "dual_worm",
            DriveKind::SingleWorm => "single_worm",
        },
        peak_error_at_reversals_m: 0.0,
        peak_joint_error_rad: 0.0,
        peak_error_elsewhere_m: 0.0,
        reversals: 3,
    };
    let mut last_sign = 1.0;
    for k in 0..steps {
        let t = k as f64 * dt;
        let tm = (t - settle).max(0.0);
        // The push: ramped in over the settling second, then following the motion.
        let ramp = (t / settle).min(1.0);
        let tau_user = Vec2::new(
            USER_TORQUE_NM[0] * if t < settle { ramp } else { (w * tm).sin() },
            USER_TORQUE_NM[1] * ramp,
        );
        let truth = arm.truth();
        let f = arm_model
            .jacobian(truth.q)
            .transpose()
            .try_inverse()
            .map(|m| m * tau_user)
            .unwrap_or_else(Vec2::zeros);
        let handle = HandleState {
            force: f,
            gripped: true,
        };
        let reading = sensors.sample(&arm, handle);
        let q = Vec2::new(reading.q[0], reading.q[1]);
        let dq = estimator.step(q, None, dt);
        // Joint 1's demand; joint 2 holds where it is.
        let qd1 = q0[0] + AMPLITUDE_RAD * (1.0 - (w * tm).cos());
        let dqd1 = if t < settle {
            0.0
        } else {
            AMPLITUDE_RAD * w * (w * tm).sin()
        };
        let ddqd1 = if t < settle {
            0.0
        } else {
            AMPLITUDE_RAD * w * w * (w * tm).cos()
        };
        if dqd1 != 0.0 {
            last_sign = dqd1.signum();
        }
        let mut motor = [0.0; 4];
        for n in 0..2 {
            let d = if n == 0 {
                JointDemand {
                    q: qd1,
                    dq: dqd1,
                    ddq: ddqd1,
                    moving: t >= settle,
                }
            } else {
                JointDemand {
                    q: q0[1],
                    dq: 0.0,
                    ddq: 0.0,
                    moving: false,
                }
            };
            let m = JointMeasurement {
                q: q[n],
                dq: dq[n],
                tau_act: reading.tau_act[n],
                motor: [
                    c.torque_constant * reading.motor_current[2 * n],
                    c.torque_constant * reading.motor_current[2 * n + 1],
                ],
            };
            let sign = if n == 0 { last_sign } else { 1.0 };
            let cmd = law.joint(n, sign, &d, &m, dt);
            motor[2 * n] = cmd.motor[0];
            motor[2 * n + 1] = cmd.motor[1];
        }
        for n in 0..2 {
            for wm in 0..2 {
                arm.joint_mut(n).set_motor_torque(wm, motor[2 * n + wm]);
            }
        }
        arm.set_handle_force(f);
        arm.step(dt);
        if t < settle {
            continue;
        }
        let tip_d = arm_model.forward(Vec2::new(qd1, q0[1]));
        let after = arm.truth();
        let e = (tip_d - after.tip).norm();
        let near = (1..=3).any(|j| (tm - f64::from(j) * PERIOD_S / 2.0).abs() <= WINDOW_S);
        if near {
            r.peak_error_at_reversals_m = r.peak_error_at_reversals_m.max(e);
            r.peak_joint_error_rad = r.peak_joint_error_rad.max((qd1 - after.q[0]).abs());
        } else {
            r.peak_error_elsewhere_m = r.peak_error_elsewhere_m.max(e);
        }
    }
    Ok(r)
}
