//! What one controller cycle decided ([`CycleOutput`]), how it becomes the command and
//! telemetry frames, and the one builder every path of the cycle fills it with.

use crate::actuator::Actuation;
use arm_model::Vec2;
use ipc_types::{command_flags, CommandMode, SensorFrame};

/// What one cycle decided, and what telemetry records of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleOutput {
    /// Joint torques to command (N m); zero when braking.
    pub tau: Vec2,
    /// How the command frame's actuation reads (joint torques or motor currents).
    pub mode: CommandMode,
    /// Motor values for [`CommandMode::MotorCurrent`] (A) or [`CommandMode::MotorTorque`]
    /// (N m), else zero.
    pub motor: [f64; 4],
    /// The direction the user should push the handle (unit vector; zero: none), for 000.
    pub pointer: [f64; 2],
    /// [`command_flags`] to send.
    pub flags: u32,
    /// Measured joint angles used (rad).
    pub q: Vec2,
    /// Estimated joint velocities (rad/s).
    pub dq: Vec2,
    /// Joint reference (rad).
    pub q_ref: Vec2,
    /// Measured tip position (m).
    pub x: Vec2,
    /// Reference tip position (m).
    pub x_ref: Vec2,
    /// Sequence number of the sensor frame used (0 = none yet).
    pub sensor_sequence: u64,
    /// Status bits of that frame.
    pub sensor_status: u32,
    /// Sample time of that frame (ns).
    pub sensor_sample_ns: u64,
    /// Plant-side round trip that frame reported (ns).
    pub round_trip_ns: u64,
    /// True if the frame was new this cycle.
    pub fresh: bool,
}

impl CycleOutput {
    /// The command frame of this cycle: sequence `sequence`, sampled at `sample_ns`, echoing
    /// the sensor frame it used. The caller sets the publish time (and its sender pid).
    pub fn command(&self, sequence: u64, sample_ns: u64) -> ipc_types::CommandFrame {
        let mut cmd = ipc_types::CommandFrame::zeroed();
        cmd.header.sequence = sequence;
        cmd.header.sample_time_ns = sample_ns;
        cmd.header.echo_sequence = self.sensor_sequence;
        cmd.header.echo_sample_time_ns = self.sensor_sample_ns;
        cmd.flags = self.flags;
        cmd.tau = [self.tau[0], self.tau[1]];
        cmd.mode = self.mode as u32;
        cmd.motor = self.motor;
        cmd.pointer = self.pointer;
        cmd
    }

    /// The telemetry frame of this cycle: everything the cycle decided, at scenario time
    /// `t_s`, cycle `index` released at `release_ns`. The caller adds the timing figures and
    /// the header's sequence and publish time.
    pub fn telemetry(&self, t_s: f64, index: u64, release_ns: u64) -> ipc_types::TelemetryFrame {
        let mut tf = ipc_types::TelemetryFrame::zeroed();
        tf.header.sample_time_ns = release_ns;
        tf.header.echo_sequence = self.sensor_sequence;
        tf.header.echo_sample_time_ns = self.sensor_sample_ns;
        tf.cycle = index;
        tf.release_ns = release_ns;
        tf.round_trip_ns = self.round_trip_ns;
        tf.t_s = t_s;
        tf.q = [self.q[0], self.q[1]];
        tf.dq = [self.dq[0], self.dq[1]];
        tf.q_ref = [self.q_ref[0], self.q_ref[1]];
        tf.x = [self.x[0], self.x[1]];
        tf.x_ref = [self.x_ref[0], self.x_ref[1]];
        tf.tau = [self.tau[0], self.tau[1]];
        tf.sensor_sequence = self.sensor_sequence;
        tf.sensor_status = self.sensor_status;
        tf.command_flags = self.flags;
        tf
    }
}

impl CycleOutput {
    /// A braking output (zero torque, `BRAKE`) that used frame `used` (if any); `fresh` if
    /// that frame was new this cycle. The other builders fill in what the cycle decided.
    pub(crate) fn braking(used: Option<&SensorFrame>, fresh: bool, act: Actuation) -> Self {
        Self {
            tau: Vec2::zeros(),
            mode: act.mode,
            motor: act.motor,
            pointer: [0.0; 2],
            flags: command_flags::BRAKE,
            q: Vec2::zeros(),
            dq: Vec2::zeros(),
            q_ref: Vec2::zeros(),
            x: Vec2::zeros(),
            x_ref: Vec2::zeros(),
            sensor_sequence: used.map(|f| f.header.sequence).unwrap_or(0),
            sensor_status: used.map(|f| f.status).unwrap_or(0),
            sensor_sample_ns: used.map(|f| f.header.sample_time_ns).unwrap_or(0),
            round_trip_ns: used.map(|f| f.round_trip_ns).unwrap_or(0),
            fresh,
        }
    }

    /// The measured state: joint angles, rates, and the tip they put it at.
    pub(crate) fn measured(mut self, q: Vec2, dq: Vec2, x: Vec2) -> Self {
        self.q = q;
        self.dq = dq;
        self.x = x;
        self
    }

    /// The references used.
    pub(crate) fn reference(mut self, q_ref: Vec2, x_ref: Vec2) -> Self {
        self.q_ref = q_ref;
        self.x_ref = x_ref;
        self
    }

    /// Joint torques `tau` commanded through the actuator interface (`act`), enabled.
    pub(crate) fn joint_torque(mut self, tau: Vec2, act: Actuation) -> Self {
        self.tau = tau;
        self.mode = act.mode;
        self.motor = act.motor;
        self.flags = command_flags::ENABLE;
        self
    }

    /// Worm motor torques commanded directly (the joint torques stay zero), enabled.
    pub(crate) fn motor_torque(mut self, motor: [f64; 4]) -> Self {
        self.tau = Vec2::zeros();
        self.mode = CommandMode::MotorTorque;
        self.motor = motor;
        self.flags = command_flags::ENABLE;
        self
    }

    /// The direction the user should push (000's pointer).
    pub(crate) fn pointer(mut self, p: Vec2) -> Self {
        self.pointer = [p[0], p[1]];
        self
    }
}
