//! The dual-worm rig behind hw-driver's [`Hardware`] trait: physics advanced by whole periods
//! to each sample time, the virtual operator acting on the handle, motor torques (alpha1,
//! beta1, alpha2, beta2) applied with zero-order hold, the published pointer shown to the
//! operator, the truth counters, and `safe_stop` cutting the motors (the worms self-lock); its
//! constructor from a scenario, and its truth as an [`EmulatedPlant`].

use super::arm::{DriveKind, DualWormArm};
use super::config::{DualWormPlantConfig, WormRigConfig};
use super::operator::{HandleState, PathView, VirtualOperator};
use super::operator_config::OperatorConfig;
use super::sensors::DualWormSensors;
use super::truth::{MotionTruth, TruthRecorder};
use crate::error::PlantBuildError;
use crate::plant::EmulatedPlant;
use arm_model::{ArmParams, ArmState, Vec2};
use hw_driver::{
    sensors, Actuation, ActuatorLimits, Capabilities, Hardware, HwError, ModeSet, ReadOutcome,
    Sample, SensorReading,
};
use ipc_types::CommandMode;
use scenarios::{GuidedCircleConfig, PlantModel};

/// Everything the rig is built from.
#[derive(Debug, Clone)]
pub struct RigSpec<'a> {
    /// The rigid links.
    pub arm: &'a ArmParams,
    /// `[plant.dual_worm]`.
    pub plant: &'a DualWormPlantConfig,
    /// Dual or single worm.
    pub kind: DriveKind,
    /// `[plant.operator]`.
    pub operator: &'a OperatorConfig,
    /// The path shown to the operator.
    pub path: &'a GuidedCircleConfig,
    /// Initial link angles (rad).
    pub initial_q: [f64; 2],
    /// Encoder counts per revolution.
    pub encoder_counts_per_rev: u32,
    /// The plant's period (ns).
    pub period_ns: u64,
    /// F_u,min for the "without the user" counter (N).
    pub f_u_min: f64,
}

/// The emulated rig of paper 000.
#[derive(Debug, Clone)]
pub struct DualWormEmulator {
    arm: DualWormArm,
    kind: DriveKind,
    operator: VirtualOperator,
    sensors: DualWormSensors,
    truth: TruthRecorder,
    period_ns: u64,
    last_sample_ns: Option<u64>,
    pointer: [f64; 2],
    handle: HandleState,
    /// The largest worm motor torque the drive delivers (N m): K_t at the current limit.
    motor_torque_limit_nm: f64,
    /// The motors are cut (`safe_stop`, or not yet powered): the worms alone hold the arm.
    unpowered: bool,
    /// Drive travel per joint since the motors were last cut (rad).
    travel_unpowered: [f64; 2],
    /// Largest of those since the start (rad): the self-lock's truth.
    moved_unpowered: f64,
    /// Periods integrated so far.
    pub periods: u64,
}

impl DualWormEmulator {
    /// The rig at rest at its initial pose, motors unpowered, the operator not yet acting.
    pub fn new(spec: &RigSpec<'_>) -> Self {
        let mut arm = DualWormArm::new(spec.arm, spec.plant, spec.kind, spec.initial_q);
        let mut operator = VirtualOperator::new(spec.operator, PathView::new(spec.path));
        let handle = operator.step(0.0, 0.0, arm.truth().tip, [0.0; 2]);
        arm.set_handle_force(handle.force);
        let mut truth = TruthRecorder::new(spec.f_u_min);
        truth.record(&arm, handle);
        Self {
            arm,
            kind: spec.kind,
            operator,
            sensors: DualWormSensors::new(&spec.plant.sensors, spec.encoder_counts_per_rev),
            truth,
            period_ns: spec.period_ns.max(1),
            last_sample_ns: None,
            pointer: [0.0; 2],
            handle,
            motor_torque_limit_nm: spec.plant.motor.torque_constant
                * spec.plant.motor.current_limit_a,
            unpowered: true,
            travel_unpowered: [0.0; 2],
            moved_unpowered: 0.0,
            periods: 0,
        }
    }

    /// The physics (true state).
    pub fn arm(&self) -> &DualWormArm {
        &self.arm
    }

    /// The hand on the handle now.
    pub fn handle(&self) -> HandleState {
        self.handle
    }

    /// The truth counters so far.
    pub fn truth(&self) -> MotionTruth {
        self.truth.counters()
    }

    /// Each joint's drive motion in the last period (rad).
    pub fn last_drive_motion(&self) -> [f64; 2] {
        self.truth.last_motion()
    }

    /// Time since start (s).
    pub fn t_s(&self) -> f64 {
        self.periods as f64 * self.period_ns as f64 * 1e-9
    }

    /// One period of physics: the operator acts (zero-order hold over the period), the arm
    /// integrates, the truth counters see the result.
    pub fn advance_period(&mut self) {
        let dt = self.period_ns as f64 * 1e-9;
        let t = self.t_s() + dt;
        self.handle = self
            .operator
            .step(t, dt, self.arm.truth().tip, self.pointer);
        self.arm.set_handle_force(self.handle.force);
        self.arm.step(dt);
        self.periods += 1;
        self.truth.record(&self.arm, self.handle);
        if self.unpowered {
            // Drive motion (the wheel following a worm that gave way, not elastic deflection
            // or backlash travel) with the motors cut: the self-lock did not hold.
            let m = self.truth.last_motion();
            for (travel, motion) in self.travel_unpowered.iter_mut().zip(m) {
                *travel += motion.abs();
                self.moved_unpowered = self.moved_unpowered.max(*travel);
            }
        }
    }

    /// Samples every sensor now (no time passes).
    pub fn sample(&mut self) -> SensorReading {
        self.sensors.sample(&self.arm, self.handle)
    }

    /// Applies motor torques `[alpha1, beta1, alpha2, beta2]` (N m) and shows `pointer`.
    pub fn apply(&mut self, motor: [f64; 4], pointer: [f64; 2]) {
        self.unpowered = false;
        self.travel_unpowered = [0.0; 2];
        for n in 0..2 {
            for w in 0..2 {
                self.arm.joint_mut(n).set_motor_torque(w, motor[2 * n + w]);
            }
        }
        self.pointer = pointer;
    }

    /// Cuts every motor: the worms self-lock and hold the arm.
    pub fn unpower(&mut self) {
        self.arm.unpower();
        self.unpowered = true;
    }

    /// Plant truth: the largest drive travel of a joint (rad) while the motors were cut,
    /// from the integrated state: 0 while the worms self-lock as they must.
    pub fn moved_while_unpowered_rad(&self) -> f64 {
        self.moved_unpowered
    }

    /// The tip now (true, m).
    pub fn tip(&self) -> Vec2 {
        self.arm.truth().tip
    }
}

/// The rig's sensors: encoders, strain gauges, armature currents, the handle's force sensor
/// and dead-man switch; no tachometers (000's rig estimates velocity).
const RIG_SENSORS: u32 =
    sensors::JOINT_TORQUE | sensors::MOTOR_CURRENT | sensors::HANDLE_FORCE | sensors::DEADMAN;

impl Hardware for DualWormEmulator {
    fn backend_kind(&self) -> hw_driver::BackendKind {
        // A software model: fault injection is allowed (finding 12).
        hw_driver::BackendKind::Emulated
    }

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            modes: ModeSet::only(CommandMode::MotorTorque),
            sensors: RIG_SENSORS,
            // One period of physics and of the virtual operator is integrated inside `read`.
            max_read_block_ns: self.period_ns / 2,
            limits: ActuatorLimits {
                // Joint torques are not an output of this rig.
                joint_torque_nm: [0.0; 2],
                motor: [self.motor_torque_limit_nm; 4],
            },
        }
    }

    fn read(&mut self, now_ns: u64) -> Result<ReadOutcome, HwError> {
        let t_ns = match self.last_sample_ns {
            None => now_ns,
            Some(last) => {
                let periods = now_ns.saturating_sub(last) / self.period_ns;
                if periods == 0 {
                    return Ok(ReadOutcome::NoNewSample);
                }
                for _ in 0..periods {
                    self.advance_period();
                }
                last + periods * self.period_ns
            }
        };
        self.last_sample_ns = Some(t_ns);
        Ok(ReadOutcome::Sample(Sample {
            t_ns,
            reading: self.sample(),
        }))
    }

    /// `aux` is the pointer shown to the operator (unit vector, zero: none).
    fn write(&mut self, actuation: &Actuation, _now_ns: u64) -> Result<(), HwError> {
        match actuation.mode {
            CommandMode::MotorTorque => {
                self.apply(actuation.motor, actuation.aux);
                Ok(())
            }
            _ => Err(HwError::UnsupportedMode(
                "the dual-worm rig takes motor torques [alpha1, beta1, alpha2, beta2] (mode MotorTorque)",
            )),
        }
    }

    fn safe_stop(&mut self) {
        self.unpower();
    }
}

impl DualWormEmulator {
    /// The rig scenario `s` describes, with drive `kind` (the registry picks it from
    /// `[plant] model`): `[plant.dual_worm]`, `[plant.operator]` and a `guided_circle`
    /// trajectory are required (validation reports a missing one first, with the file).
    pub fn from_scenario(
        s: &scenarios::Scenario,
        kind: DriveKind,
    ) -> Result<Self, PlantBuildError> {
        let model = s.plant.model;
        let missing = |section| PlantBuildError::MissingSection { model, section };
        let Some(scenarios::TrajectoryConfig::GuidedCircle(path)) = &s.trajectory else {
            return Err(PlantBuildError::MissingPath(model));
        };
        let rig: WormRigConfig = crate::registry::settings(s)?;
        Ok(Self::new(&RigSpec {
            arm: &s.arm,
            plant: rig.dual_worm.as_ref().ok_or(missing("plant.dual_worm"))?,
            kind,
            operator: rig.operator.as_ref().ok_or(missing("plant.operator"))?,
            path,
            initial_q: s.plant.initial_q,
            encoder_counts_per_rev: rig.encoder_counts_per_rev,
            period_ns: s.timing.period_ns(),
            f_u_min: s.safety.handle.map(|h| h.f_u_min).unwrap_or(0.0),
        }))
    }
}

impl EmulatedPlant for DualWormEmulator {
    fn model(&self) -> PlantModel {
        match self.kind {
            DriveKind::DualWorm => PlantModel::DualWormArm,
            DriveKind::SingleWorm => PlantModel::SingleWormArm,
        }
    }

    /// The worms are the rig's brake: drive motion with the motors cut.
    fn moved_while_braked_rad(&self) -> f64 {
        self.moved_while_unpowered_rad()
    }

    fn periods_integrated(&self) -> u64 {
        self.periods
    }

    fn true_state(&self) -> ArmState {
        let t = self.arm.truth();
        ArmState { q: t.q, dq: t.dq }
    }

    fn motion_truth(&self) -> Option<MotionTruth> {
        Some(self.truth())
    }
}
