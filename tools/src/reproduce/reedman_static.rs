//! Paper 000's static tests on the emulated rig, plant only (no controller, motors unpowered):
//! the compliance test of Sec. 7 (10 N along y and along x at the handle in one pose), and the
//! self-locking claim of Sec. 2.1 (50 N at the handle in any direction turns no worm; the tip
//! moves only by compliance and backlash).

use crate::error::ToolError;
use arm_model::{Arm, Vec2};
use controller::laws::p000_guided::ReedmanConfig;
use plant_emulator::dual_worm::{DriveKind, DualWormEmulator, RigSpec};
use plant_emulator::dual_worm::{OperatorConfig, PushRule};
use scenarios::{Scenario, TrajectoryConfig};
use serde::Serialize;

/// The compliance test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StaticResult {
    /// Where the test was made: the tip at rest (m), the guided circle's centre.
    pub pose_tip_m: [f64; 2],
    /// Tip deflection along y per 10 N along y (mm).
    pub deflection_y_mm_per_10n: f64,
    /// Tip deflection along x per 10 N along x (mm).
    pub deflection_x_mm_per_10n: f64,
    /// The cross deflections (x under the y push, y under the x push), mm per 10 N.
    pub cross_mm_per_10n: [f64; 2],
}

/// The 50 N self-locking test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UnpoweredResult {
    /// "dual_worm" or "single_worm".
    pub drive: &'static str,
    /// Push directions tried.
    pub directions: u32,
    /// The push (N).
    pub force_n: f64,
    /// Largest worm rotation seen, any worm (rad at the worm shaft): 0 = self-locked.
    pub max_worm_rotation_rad: f64,
    /// Largest tip displacement (m).
    pub max_tip_displacement_m: f64,
    /// What compliance and backlash allow: 1.1 |J K^-1 J^T F| (joint stiffness K: the link in
    /// series with one mesh contact) plus, for one worm, the backlash times each joint's lever (m).
    pub allowed_m: f64,
    /// Drive motion the truth counters saw (rad at the wheels, summed): 0 = nothing moved.
    pub drive_travel_rad: f64,
}

fn worm_angles(e: &DualWormEmulator) -> [f64; 4] {
    let a = e.arm();
    [
        a.joint(0).worm_state(0).angle,
        a.joint(0).worm_state(1).angle,
        a.joint(1).worm_state(0).angle,
        a.joint(1).worm_state(1).angle,
    ]
}

/// A rig of `s` at link angles `q0`, pushed by a fixed-direction operator ramping to `force`
/// along `dir` over 0.5 s from t = 0.5 s; motors never powered.
fn rig(
    s: &Scenario,
    kind: DriveKind,
    q0: [f64; 2],
    dir: Vec2,
    force: f64,
) -> Result<DualWormEmulator, ToolError> {
    let bad = |what: &str| {
        ToolError::RunFailed(format!("reedman static test: the scenario has no {what}"))
    };
    let rig_config = plant_emulator::dual_worm::rig_config(s)?;
    let plant = rig_config
        .dual_worm
        .as_ref()
        .ok_or_else(|| bad("[plant.dual_worm]"))?;
    let Some(TrajectoryConfig::GuidedCircle(path)) = &s.trajectory else {
        return Err(bad("guided_circle trajectory"));
    };
    let operator = OperatorConfig {
        push: PushRule::Fixed,
        fixed_direction: Some([dir[0], dir[1]]),
        force_profile: vec![[0.0, 0.0], [0.5, 0.0], [1.0, force]],
        releases: Vec::new(),
        release_ramp_s: 0.0,
        turn_time_constant_s: 0.0,
        initial_direction: Some([dir[0], dir[1]]),
    };
    Ok(DualWormEmulator::new(&RigSpec {
        arm: &s.arm,
        plant,
        kind,
        operator: &operator,
        path,
        initial_q: q0,
        encoder_counts_per_rev: rig_config.encoder_counts_per_rev,
        period_ns: s.timing.period_ns(),
        f_u_min: 0.0,
    }))
}

/// Runs `e` until `t_end` (s).
fn run_until(e: &mut DualWormEmulator, t_end: f64) {
    while e.t_s() < t_end - 1e-9 {
        e.advance_period();
    }
}

/// The guided law's `[law]` table of `s`.
fn law_config(s: &Scenario) -> Result<ReedmanConfig, ToolError> {
    Ok(ReedmanConfig::from_scenario(s, &format!("scenario {}", s.name))?.0)
}

fn centre_pose(s: &Scenario) -> Result<(Arm, Vec2, [f64; 2]), ToolError> {
    let Some(TrajectoryConfig::GuidedCircle(path)) = &s.trajectory else {
        return Err(ToolError::RunFailed(
            "reedman static test: no guided_circle trajectory".to_string(),
        ));
    };
    let arm = Arm::new(&s.arm);
    let centre = Vec2::new(path.center[0], path.center[1]);
    let elbow = law_config(s)?.elbow;
    let q = arm
        .inverse(centre, elbow)
        .map_err(|e| ToolError::RunFailed(format!("reedman static test: {e}")))?;
    Ok((arm, centre, [q[0], q[1]]))
}

/// The compliance test of 000 Sec. 7 at the guided circle's centre: tip displacement after the
/// 10 N push has settled (1.5 s), relative to the tip at rest just before it (0.5 s).
pub fn compliance(s: &Scenario) -> Result<StaticResult, ToolError> {
    let (_, centre, q0) = centre_pose(s)?;
    let deflect = |dir: Vec2| -> Result<Vec2, ToolError> {
        let mut e = rig(s, DriveKind::DualWorm, q0, dir, 10.0)?;
        run_until(&mut e, 0.5);
        let rest = e.tip();
        run_until(&mut e, 2.0);
        Ok(e.tip() - rest)
    };
    let dy = deflect(Vec2::new(0.0, 1.0))?;
    let dx = deflect(Vec2::new(1.0, 0.0))?;
    Ok(StaticResult {
        pose_tip_m: [centre[0], centre[1]],
        deflection_y_mm_per_10n: dy[1] * 1e3,
        deflection_x_mm_per_10n: dx[0] * 1e3,
        cross_mm_per_10n: [dy[0] * 1e3, dx[1] * 1e3],
    })
}

/// 000 Sec. 2.1: "no matter how much force the operator applies, motion is not allowed until
/// both motors are controlled". 50 N in eight directions at the circle's centre, unpowered.
pub fn unpowered(s: &Scenario, kind: DriveKind) -> Result<UnpoweredResult, ToolError> {
    let (arm, _, q0) = centre_pose(s)?;
    let force = 50.0;
    let rig_config = plant_emulator::dual_worm::rig_config(s)?;
    let plant = rig_config.dual_worm.as_ref().ok_or_else(|| {
        ToolError::RunFailed("reedman 50 N test: no [plant.dual_worm]".to_string())
    })?;
    let backlash = plant.backlash_deg.to_radians();
    let link = |n: usize| {
        if plant.link_compliance {
            plant.link_stiffness[n]
        } else {
            plant.rigid_link_stiffness
        }
    };
    let joint_compliance = [
        1.0 / link(0) + 1.0 / plant.mesh_stiffness,
        1.0 / link(1) + 1.0 / plant.mesh_stiffness,
    ];
    let j = arm.jacobian(Vec2::new(q0[0], q0[1]));
    let c = j
        * arm_model::Mat2::new(joint_compliance[0], 0.0, 0.0, joint_compliance[1])
        * j.transpose();
    let tip0 = arm.forward(Vec2::new(q0[0], q0[1]));
    // Lever of each joint: tip distance from that joint.
    let l1 = arm.params().link.first().map(|l| l.length).unwrap_or(0.0);
    let elbow_pos = Vec2::new(l1 * q0[0].cos(), l1 * q0[0].sin());
    let levers = [tip0.norm(), (tip0 - elbow_pos).norm()];
    let slack = match kind {
        DriveKind::DualWorm => 0.0,
        DriveKind::SingleWorm => backlash * (levers[0] + levers[1]),
    };
    // The largest |C F| over push directions: the largest singular value of C times F.
    let worst = (0..360)
        .map(|k| {
            let a = f64::from(k).to_radians();
            (c * Vec2::new(a.cos(), a.sin())).norm()
        })
        .fold(0.0, f64::max);
    let mut r = UnpoweredResult {
        drive: match kind {
            DriveKind::DualWorm => "dual_worm",
            DriveKind::SingleWorm => "single_worm",
        },
        directions: 8,
        force_n: force,
        max_worm_rotation_rad: 0.0,
        max_tip_displacement_m: 0.0,
        allowed_m: 1.1 * worst * force + slack,
        drive_travel_rad: 0.0,
    };
    for k in 0..8 {
        let a = f64::from(k) * std::f64::consts::TAU / 8.0;
        let dir = Vec2::new(a.cos(), a.sin());
        let mut e = rig(s, kind, q0, dir, force)?;
        let before = worm_angles(&e);
        run_until(&mut e, 2.0);
        let after = worm_angles(&e);
        for w in 0..4 {
            r.max_worm_rotation_rad = r.max_worm_rotation_rad.max((after[w] - before[w]).abs());
        }
        r.max_tip_displacement_m = r.max_tip_displacement_m.max((e.tip() - tip0).norm());
        let t = e.truth();
        r.drive_travel_rad += t.drive_travel_rad[0] + t.drive_travel_rad[1];
    }
    Ok(r)
}
