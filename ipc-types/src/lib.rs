//! The wire contract between a controller and a plant (emulator or real driver): frame types,
//! service names, the one agreed service configuration (checked on open), the iceoryx2 root and
//! its access model, and frame validation.
//!
//! Every frame is `#[repr(C)]`, `Copy`, fixed-size and zero-copy sendable through iceoryx2
//! shared memory. All quantities are SI (rad, rad/s, N m, A, N, s) and angles are in
//! SEEDS-SPEC "frame A" (q1 from +x, counter-clockwise positive, q2 relative to link 1).
//! Times are CLOCK_MONOTONIC nanoseconds of the one host both processes run on.

mod control;
mod control_service;
mod error;
mod event;
mod frames;
mod header;
mod identity;
mod iox2_cli;
mod peers;
mod root;
mod service;
mod validate;

pub use control::{
    ControlRequest, ControlResponse, EventFrame, RequestKind, ServiceState, StatusFrame, Text,
    ARG_BYTES, MESSAGE_BYTES, NAME_BYTES, ORIGIN_BYTES,
};
pub use control_service::{control_service_name, open_control, ControlService};
pub use error::{FrameError, IpcError};
pub use event::{EventSignal, EventWait};
pub use frames::{
    command_flags, sensor_status, CommandFrame, CommandMode, SensorFrame, TelemetryFrame,
};
pub use header::{FrameHeader, PROTOCOL_VERSION};
pub use identity::{controller_port_name, sender_of, Sender, CONTROLLER_PORT};
pub use iox2_cli::{iox2_config_toml, iox2_config_toml_for, IOX2_LOCAL_CONFIG};
pub use peers::{cleanup_dead_nodes, list_nodes, live_peers, PeerNode};
pub use root::{
    check_ipc_root, check_root_at, ipc_prefix, ipc_root, private_root_name, DEFAULT_ROOT,
    MAX_ROOT_LEN, ROOT_ENV,
};
pub use service::{
    arm_name_ok, armloop_config, create_node, open_service, service_name, validate_arm_name,
    ArmChannels, Frame, ServiceKind, ARM_NAME_RULE, DEFAULT_ARM,
};
pub use service::{event_service_name, open_event, EventKind};
pub use validate::limits;

/// Re-exported so that every crate uses the same iceoryx2 service type.
pub use iceoryx2;
