//! The Micro-Box rig's actuator, one per joint: a current reference through a 16-bit D/A
//! (002 Sec. 2: ±10 V, 16 bits) into a PWM motor driver, and a DC geared motor
//! (K_tn = 0.01595 N m/A [PAPER]; gear ratio, rotor inertia, resistance, supply and current
//! limit are the scenario's ASSUMPTIONS). The joint torque is N K_t i (002 eq. (4.11)).

use crate::rigid_plant::{DriveKind, MotorConfig};

/// One DC geared motor and its drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotor {
    /// K_t = K_e (N m/A = V s/rad).
    pub kt: f64,
    /// Gear ratio N.
    pub gear_ratio: f64,
    /// Rotor inertia (kg m^2), motor side.
    pub rotor_inertia: f64,
    resistance: f64,
    supply: f64,
    current_limit: f64,
    drive: DriveKind,
    dac_levels: f64,
    dac_full_scale: f64,
}

impl DcMotor {
    /// From the scenario's `[plant.motors]`.
    pub fn from_config(m: &MotorConfig) -> Self {
        Self {
            kt: m.torque_constant,
            gear_ratio: m.gear_ratio,
            rotor_inertia: m.rotor_inertia,
            resistance: m.resistance_ohm,
            supply: m.supply_voltage_v,
            current_limit: m.current_limit_a,
            drive: m.drive,
            dac_levels: f64::from((1u32 << (m.dac_bits - 1)) - 1),
            dac_full_scale: m.dac_full_scale_a,
        }
    }

    /// The rotor inertia seen at the joint, N^2 J_m (kg m^2).
    pub fn reflected_inertia(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.rotor_inertia
    }

    /// The current reference after the D/A: clipped to full scale and rounded to a code.
    pub fn dac(&self, i_ref: f64) -> f64 {
        let x = (i_ref / self.dac_full_scale).clamp(-1.0, 1.0);
        (x * self.dac_levels).round() / self.dac_levels * self.dac_full_scale
    }

    /// The armature current (A) for a D/A output `i_dac` at joint rate `dq` (rad/s).
    pub fn current(&self, i_dac: f64, dq: f64) -> f64 {
        let back_emf = self.kt * self.gear_ratio * dq;
        let r = self.resistance;
        let i = match self.drive {
            // PWM voltage drive: the driver applies V = R i_ref (within the supply); the
            // back-EMF subtracts (armature inductance neglected: L/R << 1 ms, ASSUMPTION).
            DriveKind::Voltage => ((r * i_dac).clamp(-self.supply, self.supply) - back_emf) / r,
            // Current loop: i = i_ref as long as the supply can push it against the back-EMF.
            DriveKind::Current => {
                i_dac.clamp((-self.supply - back_emf) / r, (self.supply - back_emf) / r)
            }
        };
        i.clamp(-self.current_limit, self.current_limit)
    }

    /// Joint torque for armature current `i` (N m).
    pub fn joint_torque(&self, i: f64) -> f64 {
        self.gear_ratio * self.kt * i
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motor(drive: DriveKind) -> DcMotor {
        DcMotor::from_config(&MotorConfig {
            torque_constant: 0.01595,
            gear_ratio: 60.0,
            rotor_inertia: 1e-6,
            resistance_ohm: 4.0,
            supply_voltage_v: 12.0,
            current_limit_a: 2.0,
            drive,
            dac_bits: 16,
            dac_full_scale_a: 2.0,
        })
    }

    #[test]
    fn the_dac_rounds_to_a_16_bit_code_and_clips() {
        let m = motor(DriveKind::Voltage);
        let step = 2.0 / 32767.0;
        assert!((m.dac(0.3) - 0.3).abs() <= step / 2.0);
        assert_eq!(m.dac(5.0), 2.0);
        assert_eq!(m.dac(0.0), 0.0);
    }

    #[test]
    fn the_voltage_drive_loses_current_to_the_back_emf_and_stops_at_top_speed() {
        let m = motor(DriveKind::Voltage);
        assert!((m.current(1.0, 0.0) - 1.0).abs() < 1e-12);
        assert!(m.current(1.0, 2.0) < 1.0);
        // No-load top speed V / (K_e N) = 12.54 rad/s = 119.8 rpm (002 Sec. 2: 120 rpm).
        let top = 12.0 / (0.01595 * 60.0);
        assert!(
            m.current(3.0, top).abs() < 1e-9,
            "full duty (R i = 12 V) at top speed: no current"
        );
        assert!((top * 60.0 / core::f64::consts::TAU - 119.8).abs() < 0.1);
    }

    #[test]
    fn the_current_drive_follows_the_reference_within_the_limits() {
        let m = motor(DriveKind::Current);
        assert!((m.current(1.0, 2.0) - 1.0).abs() < 1e-12);
        assert_eq!(m.current(3.0, 0.0), 2.0);
    }
}
