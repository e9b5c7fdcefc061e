//! The dual-worm rig's sensors (000 Sec. 6): 20000-count joint encoders, strain-gauge link
//! torques, armature currents and the handle's force sensor, the analogue ones through a
//! 12-bit A/D with seeded Gaussian noise, and the dead-man switch.

use super::arm::DualWormArm;
use super::config::DualWormSensorConfig;
use super::operator::HandleState;
use crate::encoder::Encoder;
use crate::noise::NoiseSource;
use hw_driver::SensorReading;

/// A bipolar A/D converter: rounds to its step and clips at ± full scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adc {
    step: f64,
    full_scale: f64,
}

impl Adc {
    /// A `bits`-bit converter over ± `full_scale`.
    pub fn new(bits: u32, full_scale: f64) -> Self {
        Self {
            step: 2.0 * full_scale / f64::from(1u32 << bits.min(31)),
            full_scale,
        }
    }

    /// One quantisation step.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// The converted value of `v`.
    pub fn convert(&self, v: f64) -> f64 {
        ((v / self.step).round() * self.step).clamp(-self.full_scale, self.full_scale)
    }
}

/// Every sensor of the rig.
#[derive(Debug, Clone)]
pub struct DualWormSensors {
    encoder: Encoder,
    torque: Adc,
    current: Adc,
    force: Adc,
    noise: NoiseSource,
    torque_noise: f64,
    current_noise: f64,
    force_noise: f64,
}

impl DualWormSensors {
    /// The sensors of `[plant.dual_worm.sensors]` with `counts_per_rev` encoders.
    pub fn new(c: &DualWormSensorConfig, counts_per_rev: u32) -> Self {
        Self {
            encoder: Encoder::new(counts_per_rev),
            torque: Adc::new(c.adc_bits, c.torque_full_scale),
            current: Adc::new(c.adc_bits, c.current_full_scale),
            force: Adc::new(c.adc_bits, c.force_full_scale),
            noise: NoiseSource::new(c.seed),
            torque_noise: c.torque_noise,
            current_noise: c.current_noise,
            force_noise: c.force_noise,
        }
    }

    /// Samples everything now. The encoders sit on the joint shafts (wheel side, ASSUMPTION:
    /// the compliance the paper blames for its error lies outboard of them, so the controller
    /// cannot see it); the gauges measure the torque through the compliance (tau_act).
    pub fn sample(&mut self, arm: &DualWormArm, handle: HandleState) -> SensorReading {
        let truth = arm.truth();
        let mut tau_act = [0.0; 2];
        let mut current = [0.0; 4];
        for n in 0..2 {
            tau_act[n] = self
                .torque
                .convert(truth.tau_act[n] + self.noise.normal(self.torque_noise));
            let joint = arm.joint(n);
            for w in 0..2 {
                let i = joint.motor_current(w);
                current[2 * n + w] = if w < joint.worm_count() {
                    self.current
                        .convert(i + self.noise.normal(self.current_noise))
                } else {
                    0.0
                };
            }
        }
        let mut force = [0.0; 2];
        for (k, f) in force.iter_mut().enumerate() {
            *f = self
                .force
                .convert(handle.force[k] + self.noise.normal(self.force_noise));
        }
        let drive = arm.drive_torques();
        SensorReading {
            q: [
                self.encoder.measure(truth.theta[0]),
                self.encoder.measure(truth.theta[1]),
            ],
            dq: None,
            tau_act,
            motor_current: current,
            handle_force: force,
            deadman_closed: handle.gripped,
            applied_tau: [drive[0], drive[1]],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_12_bit_converter_rounds_to_its_step_and_clips() {
        let a = Adc::new(12, 50.0);
        assert!((a.step() - 100.0 / 4096.0).abs() < 1e-15);
        assert_eq!(a.convert(0.004), 0.0);
        assert!((a.convert(1.0) - 41.0 * a.step()).abs() < 1e-12);
        assert_eq!(a.convert(80.0), 50.0);
        assert_eq!(a.convert(-80.0), -50.0);
    }
}
