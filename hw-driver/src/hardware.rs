//! The seam between the driver loop and a plant: three methods, plain data in and out.

use crate::error::HwError;
use ipc_types::CommandMode;

/// Everything the sensors report at one instant (SI units, frame A).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorReading {
    /// Joint angles from the encoders (rad, quantized as the encoders report them).
    pub q: [f64; 2],
    /// Measured joint velocities (rad/s), if the hardware has velocity sensors.
    pub dq: Option<[f64; 2]>,
    /// Link torques from joint torque sensors (N m); zero if absent.
    pub tau_act: [f64; 2],
    /// Motor armature currents (A); zero if absent.
    pub motor_current: [f64; 4],
    /// User force at the handle (N); zero if absent.
    pub handle_force: [f64; 2],
    /// The handle's dead-man switch is closed.
    pub deadman_closed: bool,
    /// Joint torques applied during the last period (N m).
    pub applied_tau: [f64; 2],
}

/// One validated actuation to apply until the next one (zero-order hold).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// How to read `tau` / `motor`.
    pub mode: CommandMode,
    /// Joint torques (N m) in [`CommandMode::JointTorque`].
    pub tau: [f64; 2],
    /// Motor torques (N m) in [`CommandMode::MotorTorque`].
    pub motor: [f64; 4],
    /// The command's pointer: the unit vector (x, y) in which the user should push the handle
    /// now (zero: none), for a handle's direction indicator or the virtual operator (000).
    pub pointer: [f64; 2],
}

/// A plant the driver loop can serve: the emulator, or a real arm's I/O.
pub trait Hardware {
    /// Samples every sensor at `now_ns` (CLOCK_MONOTONIC; an emulator advances its physics to
    /// this time first).
    fn read(&mut self, now_ns: u64) -> Result<SensorReading, HwError>;
    /// Applies one validated actuation from `now_ns` on.
    fn write(&mut self, actuation: &Actuation, now_ns: u64) -> Result<(), HwError>;
    /// Brake / zero torque. Called on command timeout, invalid commands and shutdown; must not fail.
    fn safe_stop(&mut self);
}
