//! The header every frame starts with: protocol version, sequence number, timestamps, echo.

use iceoryx2::prelude::ZeroCopySend;

/// Bumped whenever a frame layout or meaning changes; a peer with another version is rejected.
/// 2: `ControlRequest::origin` (requests from other hosts).
pub const PROTOCOL_VERSION: u32 = 2;

/// Common header of every frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
pub struct FrameHeader {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol_version: u32,
    /// Process id of the sender, so that the peer can watch for its death (0 = unknown).
    pub sender_pid: u32,
    /// Sequence number of this frame on its channel, starting at 1 (0 means "none").
    pub sequence: u64,
    /// CLOCK_MONOTONIC time (ns) at which the data in the frame was sampled.
    pub sample_time_ns: u64,
    /// CLOCK_MONOTONIC time (ns) at which the frame was published.
    pub publish_time_ns: u64,
    /// Sequence number of the newest frame received from the peer when this one was built
    /// (0 = none received yet).
    pub echo_sequence: u64,
    /// `sample_time_ns` of that echoed peer frame (0 = none).
    pub echo_sample_time_ns: u64,
}

impl FrameHeader {
    /// A header of the current protocol version with everything else zero.
    pub const fn new() -> Self {
        Self {
            protocol_version: PROTOCOL_VERSION,
            sender_pid: 0,
            sequence: 0,
            sample_time_ns: 0,
            publish_time_ns: 0,
            echo_sequence: 0,
            echo_sample_time_ns: 0,
        }
    }
}

impl Default for FrameHeader {
    fn default() -> Self {
        Self::new()
    }
}
