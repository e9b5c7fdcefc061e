//! How a sample becomes a sensor frame's payload and status bits: the sensors present (from
//! the hardware's capabilities) and the drive state the command watchdog is in.

use crate::command_guard::{BrakeCause, DriveState};
use crate::hardware::{sensors, Capabilities, SensorReading};
use ipc_types::{sensor_status, SensorFrame};

/// The status bit of each sensor that has one on the wire (velocity is set per reading).
const PRESENT_BITS: [(u32, u32); 4] = [
    (sensors::JOINT_TORQUE, sensor_status::HAS_JOINT_TORQUE),
    (sensors::MOTOR_CURRENT, sensor_status::HAS_MOTOR_CURRENT),
    (sensors::HANDLE_FORCE, sensor_status::HAS_HANDLE_FORCE),
    (sensors::DEADMAN, sensor_status::HAS_DEADMAN),
];

/// The sensor frame (payload and status bits; header and echo left to the caller) for a
/// reading taken with `caps` in drive state `state`. Absent sensors are sent as zero with their
/// `HAS_*` bit clear, whatever the reading held.
pub fn sensor_frame(
    r: &SensorReading,
    caps: &Capabilities,
    state: DriveState,
    invalid_in_a_row: u32,
) -> SensorFrame {
    let mut f = SensorFrame::zeroed();
    f.q = r.q;
    if let (Some(dq), true) = (r.dq, caps.has(sensors::JOINT_VELOCITY)) {
        f.dq = dq;
        f.status |= sensor_status::HAS_VELOCITY;
    }
    for (sensor, bit) in PRESENT_BITS {
        if caps.has(sensor) {
            f.status |= bit;
        }
    }
    if caps.has(sensors::JOINT_TORQUE) {
        f.tau_act = r.tau_act;
    }
    if caps.has(sensors::MOTOR_CURRENT) {
        f.motor_current = r.motor_current;
    }
    if caps.has(sensors::HANDLE_FORCE) {
        f.handle_force = r.handle_force;
    }
    if r.deadman_closed && caps.has(sensors::DEADMAN) {
        f.status |= sensor_status::DEADMAN_CLOSED;
    }
    f.applied_tau = r.applied_tau;
    f.invalid_commands = invalid_in_a_row;
    f.status |= match state {
        DriveState::Running => 0,
        DriveState::WaitingForCommand => sensor_status::BRAKED | sensor_status::WAITING_FOR_COMMAND,
        DriveState::Braked(BrakeCause::CommandStale) => {
            sensor_status::BRAKED | sensor_status::COMMAND_STALE
        }
        DriveState::Braked(BrakeCause::InvalidCommands) => {
            sensor_status::BRAKED | sensor_status::INVALID_COMMANDS
        }
        DriveState::Braked(BrakeCause::StopRequested) => {
            sensor_status::BRAKED | sensor_status::STOP_REQUESTED
        }
    };
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hardware::ModeSet;
    use ipc_types::CommandMode;

    fn caps(sensors: u32) -> Capabilities {
        Capabilities {
            modes: ModeSet::only(CommandMode::JointTorque),
            sensors,
            max_read_block_ns: 1,
            limits: crate::mock::MOCK_CAPABILITIES.limits,
        }
    }

    #[test]
    fn an_absent_sensor_is_sent_as_absent_not_as_zero() {
        let r = SensorReading {
            tau_act: [1.0, 2.0],
            handle_force: [3.0, 4.0],
            deadman_closed: true,
            ..Default::default()
        };
        let f = sensor_frame(&r, &caps(0), DriveState::Running, 0);
        assert_eq!((f.tau_act, f.handle_force), ([0.0; 2], [0.0; 2]));
        assert!(!f.has(sensor_status::HAS_JOINT_TORQUE));
        assert!(!f.has(sensor_status::DEADMAN_CLOSED));
        let f = sensor_frame(&r, &caps(sensors::ALL), DriveState::Running, 0);
        assert_eq!((f.tau_act, f.handle_force), ([1.0, 2.0], [3.0, 4.0]));
        assert!(f.has(
            sensor_status::HAS_JOINT_TORQUE
                | sensor_status::HAS_HANDLE_FORCE
                | sensor_status::HAS_MOTOR_CURRENT
                | sensor_status::HAS_DEADMAN
                | sensor_status::DEADMAN_CLOSED
        ));
    }
}
