//! The three frame types: sensor (plant → controller), command (controller → plant), telemetry.

use crate::header::FrameHeader;
use iceoryx2::prelude::ZeroCopySend;

/// Bits of [`SensorFrame::status`].
pub mod sensor_status {
    /// The plant is braking (zero torque, holding brake engaged).
    pub const BRAKED: u32 = 1 << 0;
    /// No valid command arrived yet since start (or since the last re-arm request).
    pub const WAITING_FOR_COMMAND: u32 = 1 << 1;
    /// The command timeout expired; latched until a command carrying `REARM`.
    pub const COMMAND_STALE: u32 = 1 << 2;
    /// The handle's dead-man switch is closed (a hand holds it).
    pub const DEADMAN_CLOSED: u32 = 1 << 3;
    /// `dq` holds a measured joint velocity (else it is zero and must be estimated).
    pub const HAS_VELOCITY: u32 = 1 << 4;
    /// Invalid commands were rejected in a row and the plant braked.
    pub const INVALID_COMMANDS: u32 = 1 << 5;
    /// The controller asked the plant to stop (end of run); braked without a fault.
    pub const STOP_REQUESTED: u32 = 1 << 6;
    /// The plant has joint torque sensors: `tau_act` is measured (else it is zero and means
    /// nothing: a law that needs it must refuse to run, not read 0 N m).
    pub const HAS_JOINT_TORQUE: u32 = 1 << 7;
    /// The plant has motor current sensors: `motor_current` is measured (else zero).
    pub const HAS_MOTOR_CURRENT: u32 = 1 << 8;
    /// The plant has a handle force sensor: `handle_force` is measured (else zero).
    pub const HAS_HANDLE_FORCE: u32 = 1 << 9;
    /// The plant has a dead-man switch: `DEADMAN_CLOSED` means something (else it is never set).
    pub const HAS_DEADMAN: u32 = 1 << 10;
}

/// Bits of [`CommandFrame::flags`].
pub mod command_flags {
    /// The controller is operational and wants this actuation applied.
    pub const ENABLE: u32 = 1 << 0;
    /// Explicit re-arm: clears a latched driver-side stop if the command is otherwise valid.
    pub const REARM: u32 = 1 << 1;
    /// The controller wants the plant to brake and hold (safe stop, end of run).
    pub const BRAKE: u32 = 1 << 2;
}

/// What [`CommandFrame`]'s actuation fields mean.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandMode {
    /// `tau` holds joint torques (N m) to apply directly.
    JointTorque = 1,
    /// `motor` holds motor torques (N m), one per motor (dual-worm joints: alpha1, beta1, alpha2, beta2).
    MotorTorque = 2,
    /// `motor[0]`, `motor[1]` hold motor current references (A) for the joint-1 and joint-2
    /// motors (the Micro-Box rig: one DC geared motor per joint behind a D/A); `tau` carries
    /// the joint torques they stand for, for telemetry only.
    MotorCurrent = 3,
}

impl CommandMode {
    /// Decodes the raw mode field.
    pub fn from_raw(raw: u32) -> Option<Self> {
        match raw {
            1 => Some(Self::JointTorque),
            2 => Some(Self::MotorTorque),
            3 => Some(Self::MotorCurrent),
            _ => None,
        }
    }
}

/// One sample of every sensor of the arm, published by the plant on every tick.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
pub struct SensorFrame {
    pub header: FrameHeader,
    /// [`sensor_status`] bits.
    pub status: u32,
    /// Consecutive invalid commands rejected so far (saturating).
    pub invalid_commands: u32,
    /// Joint angles (rad, frame A) as the encoders report them (quantized).
    pub q: [f64; 2],
    /// Joint velocities (rad/s) if `HAS_VELOCITY`, else zero.
    pub dq: [f64; 2],
    /// Measured link torques (N m) from joint torque sensors (strain gauges); zero if absent
    /// (`HAS_JOINT_TORQUE` clear).
    pub tau_act: [f64; 2],
    /// Motor armature currents (A), up to four motors; zero if absent (`HAS_MOTOR_CURRENT`).
    pub motor_current: [f64; 4],
    /// Force the user applies at the handle (N, x and y); zero if absent (`HAS_HANDLE_FORCE`).
    pub handle_force: [f64; 2],
    /// Joint torques the plant applied during the last period (N m).
    pub applied_tau: [f64; 2],
    /// Plant-side round trip of the newest command: its receipt − the sample time of the
    /// sensor frame it echoed (ns, 0 = none yet).
    pub round_trip_ns: u64,
    /// Sequence gaps seen on the command channel so far.
    pub command_frames_lost: u64,
}

/// One actuation request from the controller.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
pub struct CommandFrame {
    /// `echo_sequence`/`echo_sample_time_ns` name the sensor frame this command was computed from.
    pub header: FrameHeader,
    /// [`CommandMode`] as `u32`.
    pub mode: u32,
    /// [`command_flags`] bits.
    pub flags: u32,
    /// Joint torques (N m) for [`CommandMode::JointTorque`].
    pub tau: [f64; 2],
    /// Motor torques (N m) for [`CommandMode::MotorTorque`], or motor currents (A) for
    /// [`CommandMode::MotorCurrent`].
    pub motor: [f64; 4],
    /// Unit vector (x, y) in which the user should push the handle now; zero when none. The
    /// driver side carries it opaquely as the plant's auxiliary output (`hw_driver::Actuation::aux`).
    pub pointer: [f64; 2],
}

/// One controller cycle as it happened, for monitors and recorders (lossy channel).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
pub struct TelemetryFrame {
    pub header: FrameHeader,
    /// Controller cycle index k (release k = t0 + k T).
    pub cycle: u64,
    /// Release time of this cycle (ns).
    pub release_ns: u64,
    /// Wake-up latency (ns): thread resumed − release.
    pub wakeup_latency_ns: u64,
    /// Execution time (ns): command published − wake-up.
    pub execution_ns: u64,
    /// Sensor-to-command (ns): command published − sample time of the sensor frame used.
    pub sensor_to_command_ns: u64,
    /// Plant-side round trip reported in the sensor frame (ns).
    pub round_trip_ns: u64,
    /// Time since the start of the scenario (s).
    pub t_s: f64,
    /// Measured joint angles (rad).
    pub q: [f64; 2],
    /// Estimated joint velocities (rad/s).
    pub dq: [f64; 2],
    /// Reference joint angles (rad).
    pub q_ref: [f64; 2],
    /// Measured tip position (m).
    pub x: [f64; 2],
    /// Reference tip position (m).
    pub x_ref: [f64; 2],
    /// Commanded joint torques (N m).
    pub tau: [f64; 2],
    /// Sequence number of the sensor frame used.
    pub sensor_sequence: u64,
    /// Sensor status bits of that frame.
    pub sensor_status: u32,
    /// Command flags sent.
    pub command_flags: u32,
}

macro_rules! zeroed_frame {
    ($t:ty) => {
        impl Default for $t {
            fn default() -> Self {
                Self::zeroed()
            }
        }
    };
}

impl SensorFrame {
    /// A frame with a current-version header and every value zero.
    pub const fn zeroed() -> Self {
        Self {
            header: FrameHeader::new(),
            status: 0,
            invalid_commands: 0,
            q: [0.0; 2],
            dq: [0.0; 2],
            tau_act: [0.0; 2],
            motor_current: [0.0; 4],
            handle_force: [0.0; 2],
            applied_tau: [0.0; 2],
            round_trip_ns: 0,
            command_frames_lost: 0,
        }
    }
    /// True if every bit of `bits` is set in `status`.
    pub fn has(&self, bits: u32) -> bool {
        self.status & bits == bits
    }
}

impl CommandFrame {
    /// A joint-torque frame with a current-version header, no flags and zero actuation.
    pub const fn zeroed() -> Self {
        Self {
            header: FrameHeader::new(),
            mode: CommandMode::JointTorque as u32,
            flags: 0,
            tau: [0.0; 2],
            motor: [0.0; 4],
            pointer: [0.0; 2],
        }
    }
    /// True if every bit of `bits` is set in `flags`.
    pub fn has(&self, bits: u32) -> bool {
        self.flags & bits == bits
    }
}

impl TelemetryFrame {
    /// A frame with a current-version header and every value zero.
    pub const fn zeroed() -> Self {
        Self {
            header: FrameHeader::new(),
            cycle: 0,
            release_ns: 0,
            wakeup_latency_ns: 0,
            execution_ns: 0,
            sensor_to_command_ns: 0,
            round_trip_ns: 0,
            t_s: 0.0,
            q: [0.0; 2],
            dq: [0.0; 2],
            q_ref: [0.0; 2],
            x: [0.0; 2],
            x_ref: [0.0; 2],
            tau: [0.0; 2],
            sensor_sequence: 0,
            sensor_status: 0,
            command_flags: 0,
        }
    }
}

zeroed_frame!(SensorFrame);
zeroed_frame!(CommandFrame);
zeroed_frame!(TelemetryFrame);
