//! The rigid-arm plants behind hw-driver's [`Hardware`] trait: one piece of code,
//! [`RigidPlant`], samples the rigid arm for both — physics advanced by whole periods to each
//! sample time, encoders quantized after the scenario's seeded noise, the command held
//! (zero-order hold), the brake on `safe_stop` — and a [`Drive`] says how commands reach the
//! joints: [`JointTorques`] (the rigid arm) or [`MotorCurrents`] (the Micro-Box rig,
//! `drives.rs`).

mod brake;
mod config;
mod drives;

pub use brake::HoldingBrake;
pub use config::{
    validate_encoder, DriveKind, FrictionConfig, MotorConfig, NoiseConfig, RigidPlantConfig,
};
pub use drives::{microbox_rig, rigid_arm, JointTorques, MotorCurrents};

use crate::dc_motor::DcMotor;
use crate::encoder::Encoder;
use crate::friction::JointFriction;
use crate::loads::Loads;
use crate::noise::NoiseSource;
use crate::plant::EmulatedPlant;
use crate::rigid_arm::RigidArm;
use arm_model::{ArmState, Vec2};
use hw_driver::{
    sensors, Actuation, ActuatorLimits, Capabilities, Hardware, HwError, ModeSet, ReadOutcome,
    Sample, SensorReading,
};
use ipc_types::CommandMode;
use scenarios::{PlantModel, Scenario, ScenarioError};

/// The registry's validator of `model = "rigid_arm"` and `"microbox_rig"`: their own keys
/// deserialize into [`RigidPlantConfig`] and pass its checks.
pub fn validate(s: &Scenario, file: &str) -> Result<(), ScenarioError> {
    s.plant_settings::<RigidPlantConfig>(file)?
        .validate(s, file)
}

/// How commands reach the rigid arm's joints: all that tells the rigid-arm plants apart.
pub trait Drive {
    /// The model this drive makes of the rigid arm.
    const MODEL: PlantModel;
    /// The one command mode it takes.
    const MODE: CommandMode;
    /// Why `write` refuses any other mode.
    const REFUSAL: &'static str;
    /// Applies an actuation in [`Drive::MODE`] from now on (and releases the brake).
    fn apply(arm: &mut RigidArm, actuation: &Actuation);
}

/// The rigid arm of a scenario, driven by `D`.
#[derive(Debug, Clone)]
pub struct RigidPlant<D> {
    plant: RigidArm,
    encoder: Encoder,
    velocity_sensor: bool,
    noise: Option<(NoiseConfig, NoiseSource)>,
    limits: ActuatorLimits,
    period_ns: u64,
    last_sample_ns: Option<u64>,
    periods: u64,
    drive: std::marker::PhantomData<D>,
}

/// The rigid arm, joint torques applied directly (SEEDS-SPEC §0.2).
pub type RigidArmPlant = RigidPlant<JointTorques>;

/// The Micro-Box rig of 002: the rigid arm driven by a DC gearmotor per joint, taking motor
/// currents, with current sensors.
pub type MicroboxRig = RigidPlant<MotorCurrents>;

impl<D: Drive> RigidPlant<D> {
    /// The scenario's rigid arm at its initial state (its own keys `p`), with `motors` (if
    /// any) driving it.
    fn new(s: &Scenario, p: &RigidPlantConfig, motors: Option<[DcMotor; 2]>) -> Self {
        let loads = Loads::new(
            p.friction.as_ref().map(JointFriction::from_config),
            p.disturbance
                .as_ref()
                .map(scenarios::DisturbanceConfig::model),
            motors,
        );
        let plant = RigidArm::new(&s.arm, s.plant.initial_q, s.plant.initial_dq, p.substeps)
            .with_loads(loads)
            .with_brake(HoldingBrake::new(p.brake_holding_torque()));
        Self {
            plant,
            encoder: Encoder::new(p.encoder_counts_per_rev),
            velocity_sensor: p.velocity_sensor,
            noise: p
                .noise
                .as_ref()
                .map(|n| (n.clone(), NoiseSource::new(n.seed))),
            limits: ActuatorLimits {
                joint_torque_nm: p.drive_torque_limit_nm,
                // The Micro-Box drive takes current references up to its D/A's full scale
                // (the D/A clips there anyway, so the clamp changes nothing the drive would
                // have applied); the armature current itself is limited to `current_limit_a`
                // by the drive, in the motor model, against the back-EMF of a voltage drive.
                motor: p.motors.as_ref().map_or([0.0; 4], |m| {
                    [m.dac_full_scale_a, m.dac_full_scale_a, 0.0, 0.0]
                }),
            },
            period_ns: s.timing.period_ns(),
            last_sample_ns: None,
            periods: 0,
            drive: std::marker::PhantomData,
        }
    }

    /// The physics (true state, for reports and offline runs).
    pub fn plant(&self) -> &RigidArm {
        &self.plant
    }

    /// Advances the physics by whole periods up to `now_ns` (a skipped tick integrates two)
    /// and returns the time reached, or `None` if not one whole period passed since the last
    /// sample (no new sample). The drive's current ripple is drawn first in every period,
    /// the sensor noise after the last one (`sample_noisy`): offline runs repeat bit for bit.
    fn advance_to(&mut self, now_ns: u64) -> Option<u64> {
        let Some(last) = self.last_sample_ns else {
            self.last_sample_ns = Some(now_ns);
            return Some(now_ns);
        };
        let periods = now_ns.saturating_sub(last) / self.period_ns;
        let dt = self.period_ns as f64 * 1e-9;
        for _ in 0..periods {
            if let Some((cfg, rng)) = self.noise.as_mut() {
                if cfg.current_std_a > 0.0 {
                    let ripple =
                        Vec2::new(rng.normal(cfg.current_std_a), rng.normal(cfg.current_std_a));
                    self.plant.loads_mut().set_current_noise(ripple);
                }
            }
            self.plant.step(dt);
        }
        self.periods += periods;
        let reached = last + periods * self.period_ns;
        self.last_sample_ns = Some(reached);
        (periods > 0).then_some(reached)
    }

    fn reading(&self, q: Vec2, dq: Vec2) -> SensorReading {
        let tau = self.plant.applied_tau();
        let i = self.plant.loads().currents();
        SensorReading {
            q: [self.encoder.measure(q[0]), self.encoder.measure(q[1])],
            dq: self.velocity_sensor.then_some([dq[0], dq[1]]),
            tau_act: [0.0; 2],
            motor_current: [i[0], i[1], 0.0, 0.0],
            handle_force: [0.0; 2],
            deadman_closed: false,
            applied_tau: [tau[0], tau[1]],
        }
    }

    /// Samples the sensors with the scenario's seeded noise (one draw per sensor and sample).
    fn sample_noisy(&mut self) -> SensorReading {
        let s = self.plant.state();
        let (mut q, mut dq) = (s.q, s.dq);
        if let Some((cfg, rng)) = self.noise.as_mut() {
            for j in 0..2 {
                q[j] += rng.normal(cfg.q_std_rad[j]);
            }
            if self.velocity_sensor {
                for j in 0..2 {
                    dq[j] += rng.normal(cfg.dq_std_rad_s[j]);
                }
            }
        }
        self.reading(q, dq)
    }
}

impl<D: Drive> Hardware for RigidPlant<D> {
    fn backend_kind(&self) -> hw_driver::BackendKind {
        // A software model: fault injection is allowed (finding 12).
        hw_driver::BackendKind::Emulated
    }

    fn capabilities(&self) -> Capabilities {
        let mut present = 0;
        if self.velocity_sensor {
            present |= sensors::JOINT_VELOCITY;
        }
        if self.plant.loads().has_motors() {
            present |= sensors::MOTOR_CURRENT;
        }
        Capabilities {
            modes: ModeSet::only(D::MODE),
            sensors: present,
            // One period of physics is integrated inside `read`; it must end well within the
            // period so that the tick can still publish, take commands and apply them.
            max_read_block_ns: self.period_ns / 2,
            limits: self.limits,
        }
    }

    fn read(&mut self, now_ns: u64) -> Result<ReadOutcome, HwError> {
        Ok(match self.advance_to(now_ns) {
            Some(t_ns) => ReadOutcome::Sample(Sample {
                t_ns,
                reading: self.sample_noisy(),
            }),
            None => ReadOutcome::NoNewSample,
        })
    }

    fn write(&mut self, actuation: &Actuation, _now_ns: u64) -> Result<(), HwError> {
        if actuation.mode != D::MODE {
            return Err(HwError::UnsupportedMode(D::REFUSAL));
        }
        D::apply(&mut self.plant, actuation);
        Ok(())
    }

    fn safe_stop(&mut self) {
        self.plant.brake();
    }
}

impl<D: Drive> EmulatedPlant for RigidPlant<D> {
    fn model(&self) -> PlantModel {
        D::MODEL
    }

    fn periods_integrated(&self) -> u64 {
        self.periods
    }

    fn true_state(&self) -> ArmState {
        self.plant.state()
    }

    fn moved_while_braked_rad(&self) -> f64 {
        self.plant.moved_while_braked_rad()
    }
}
