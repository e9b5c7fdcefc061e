//! The emulated arm as a [`Hardware`]: physics advanced to each sample time, encoders
//! quantized, torques applied with zero-order hold, brake on `safe_stop`.

use crate::encoder::Encoder;
use crate::rigid_arm::RigidArm;
use arm_model::Vec2;
use hw_driver::{Actuation, Hardware, HwError, SensorReading};
use ipc_types::CommandMode;
use scenarios::{PlantModel, Scenario};

/// The emulated plant of a scenario.
#[derive(Debug, Clone)]
pub struct EmulatedArm {
    plant: RigidArm,
    encoder: Encoder,
    period_ns: u64,
    last_sample_ns: Option<u64>,
    /// Periods integrated so far.
    pub periods: u64,
}

impl EmulatedArm {
    /// The plant the scenario describes, at its initial state.
    pub fn from_scenario(s: &Scenario) -> Self {
        let plant = match s.plant.model {
            PlantModel::RigidArm => RigidArm::new(
                &s.arm,
                s.plant.initial_q,
                s.plant.initial_dq,
                s.plant.substeps,
            ),
        };
        Self {
            plant,
            encoder: Encoder::new(s.plant.encoder_counts_per_rev),
            period_ns: s.timing.period_ns(),
            last_sample_ns: None,
            periods: 0,
        }
    }

    /// The rigid-arm plant (true state, for reports and offline runs).
    pub fn plant(&self) -> &RigidArm {
        &self.plant
    }

    /// Advances the physics by whole periods up to `now_ns` (a skipped tick integrates two).
    fn advance_to(&mut self, now_ns: u64) {
        let Some(last) = self.last_sample_ns else {
            self.last_sample_ns = Some(now_ns);
            return;
        };
        let periods = now_ns.saturating_sub(last) / self.period_ns;
        let dt = self.period_ns as f64 * 1e-9;
        for _ in 0..periods {
            self.plant.step(dt);
        }
        self.periods += periods;
        self.last_sample_ns = Some(last + periods * self.period_ns);
    }

    /// Samples the sensors of the current state without advancing time.
    pub fn sample(&self) -> SensorReading {
        let s = self.plant.state();
        let tau = self.plant.applied_tau();
        SensorReading {
            q: [self.encoder.measure(s.q[0]), self.encoder.measure(s.q[1])],
            dq: None,
            tau_act: [0.0; 2],
            motor_current: [0.0; 4],
            handle_force: [0.0; 2],
            deadman_closed: false,
            applied_tau: [tau[0], tau[1]],
        }
    }
}

impl Hardware for EmulatedArm {
    fn read(&mut self, now_ns: u64) -> Result<SensorReading, HwError> {
        self.advance_to(now_ns);
        Ok(self.sample())
    }

    fn write(&mut self, actuation: &Actuation, _now_ns: u64) -> Result<(), HwError> {
        match actuation.mode {
            CommandMode::JointTorque => {
                self.plant
                    .set_torque(Vec2::new(actuation.tau[0], actuation.tau[1]));
                Ok(())
            }
            CommandMode::MotorTorque => Err(HwError::UnsupportedMode(
                "the rigid-arm plant takes joint torques, not motor torques",
            )),
        }
    }

    fn safe_stop(&mut self) {
        self.plant.brake();
    }
}
