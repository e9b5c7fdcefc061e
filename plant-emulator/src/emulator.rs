//! The emulated arm as a [`Hardware`]: physics advanced to each sample time, encoders
//! quantized (after seeded noise, if the scenario asks for it), torques or motor currents
//! applied with zero-order hold, brake on `safe_stop`. Its capabilities follow the scenario's
//! plant: joint torques for the rigid arm, motor currents for the Micro-Box rig (with current
//! sensors), a velocity sensor if the scenario has one; the worm-driven rig answers for itself.

use crate::dc_motor::DcMotor;
use crate::dual_worm::DualWormEmulator;
use crate::encoder::Encoder;
use crate::friction::JointFriction;
use crate::loads::Loads;
use crate::noise::NoiseSource;
use crate::rigid_arm::RigidArm;
use arm_model::Vec2;
use hw_driver::{
    sensors, Actuation, Capabilities, Hardware, HwError, ModeSet, ReadOutcome, Sample,
    SensorReading,
};
use ipc_types::CommandMode;
use scenarios::{NoiseConfig, PlantModel, Scenario};

/// The emulated plant of a scenario.
#[derive(Debug, Clone)]
pub struct EmulatedArm {
    plant: RigidArm,
    model: PlantModel,
    encoder: Encoder,
    velocity_sensor: bool,
    noise: Option<(NoiseConfig, NoiseSource)>,
    period_ns: u64,
    last_sample_ns: Option<u64>,
    /// Periods integrated so far.
    pub periods: u64,
    /// 000's dual-worm (or single-worm) rig, which then serves every Hardware call.
    worm: Option<Box<DualWormEmulator>>,
}

impl EmulatedArm {
    /// The plant the scenario describes, at its initial state.
    pub fn from_scenario(s: &Scenario) -> Self {
        let p = &s.plant;
        let motors = match s.plant.model {
            PlantModel::RigidArm => None,
            PlantModel::MicroboxRig => p.motors.as_ref().map(|m| [DcMotor::from_config(m); 2]),
            PlantModel::DualWormArm | PlantModel::SingleWormArm => None,
        };
        let loads = Loads::new(
            p.friction.as_ref().map(JointFriction::from_config),
            p.disturbance
                .as_ref()
                .map(scenarios::DisturbanceConfig::model),
            motors,
        );
        let plant = RigidArm::new(&s.arm, p.initial_q, p.initial_dq, p.substeps).with_loads(loads);
        Self {
            plant,
            model: p.model,
            encoder: Encoder::new(p.encoder_counts_per_rev),
            velocity_sensor: p.velocity_sensor,
            noise: p
                .noise
                .as_ref()
                .map(|n| (n.clone(), NoiseSource::new(n.seed))),
            period_ns: s.timing.period_ns(),
            last_sample_ns: None,
            periods: 0,
            worm: DualWormEmulator::from_scenario(s).map(Box::new),
        }
    }

    /// 000's rig, when the scenario's plant is worm-driven (true state and truth counters).
    pub fn dual_worm(&self) -> Option<&DualWormEmulator> {
        self.worm.as_deref()
    }

    /// The plant (true state, for reports and offline runs).
    pub fn plant(&self) -> &RigidArm {
        &self.plant
    }

    /// Advances the physics by whole periods up to `now_ns` (a skipped tick integrates two)
    /// and returns the time reached, or `None` if not one whole period passed since the last
    /// sample (no new sample).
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

    /// Samples the sensors of the current state without advancing time or drawing noise.
    pub fn sample(&self) -> SensorReading {
        let s = self.plant.state();
        self.reading(s.q, s.dq)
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

    /// Samples the sensors with the scenario's seeded noise (one draw per sample).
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

impl Hardware for EmulatedArm {
    fn capabilities(&self) -> Capabilities {
        if let Some(w) = self.worm.as_deref() {
            return w.capabilities();
        }
        let modes = match self.model {
            PlantModel::RigidArm => ModeSet::only(CommandMode::JointTorque),
            PlantModel::MicroboxRig => ModeSet::only(CommandMode::MotorCurrent),
            // A worm-driven model without its rig sections takes nothing (validation says why).
            PlantModel::DualWormArm | PlantModel::SingleWormArm => ModeSet::NONE,
        };
        let mut present = 0;
        if self.velocity_sensor {
            present |= sensors::JOINT_VELOCITY;
        }
        if self.plant.loads().has_motors() {
            present |= sensors::MOTOR_CURRENT;
        }
        Capabilities {
            modes,
            sensors: present,
            // One period of physics is integrated inside `read`; it must end well within the
            // period so that the tick can still publish, take commands and apply them.
            max_read_block_ns: self.period_ns / 2,
        }
    }

    fn read(&mut self, now_ns: u64) -> Result<ReadOutcome, HwError> {
        if let Some(w) = self.worm.as_mut() {
            return w.read(now_ns);
        }
        Ok(match self.advance_to(now_ns) {
            Some(t_ns) => ReadOutcome::Sample(Sample {
                t_ns,
                reading: self.sample_noisy(),
            }),
            None => ReadOutcome::NoNewSample,
        })
    }

    fn write(&mut self, actuation: &Actuation, now_ns: u64) -> Result<(), HwError> {
        if let Some(w) = self.worm.as_mut() {
            return w.write(actuation, now_ns);
        }
        match (self.model, actuation.mode) {
            (PlantModel::RigidArm, CommandMode::JointTorque) => {
                self.plant
                    .set_torque(Vec2::new(actuation.tau[0], actuation.tau[1]));
                Ok(())
            }
            (PlantModel::MicroboxRig, CommandMode::MotorCurrent) => {
                self.plant
                    .set_motor_currents(Vec2::new(actuation.motor[0], actuation.motor[1]));
                Ok(())
            }
            (PlantModel::RigidArm, _) => Err(HwError::UnsupportedMode(
                "the rigid-arm plant takes joint torques (mode JointTorque) only",
            )),
            (PlantModel::MicroboxRig, _) => Err(HwError::UnsupportedMode(
                "the Micro-Box rig takes motor currents (mode MotorCurrent) only",
            )),
            (PlantModel::DualWormArm | PlantModel::SingleWormArm, _) => Err(HwError::UnsupportedMode(
                "the worm-driven rig needs [plant.dual_worm], [plant.operator] and a guided_circle trajectory",
            )),
        }
    }

    fn safe_stop(&mut self) {
        if let Some(w) = self.worm.as_mut() {
            w.safe_stop();
        }
        self.plant.brake();
    }
}
