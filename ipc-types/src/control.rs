//! The service-mode frames of one arm: the control service's request and response
//! (`hil/<arm>/control`, request-response), the status frame published a few times a second
//! (`hil/<arm>/status`) and one frame per safety or operator event (`hil/<arm>/events`). Text
//! travels as fixed-size, NUL-padded UTF-8 ([`Text`]), so every frame stays `#[repr(C)]`,
//! `Copy` and zero-copy sendable.

use crate::error::FrameError;
use crate::header::FrameHeader;
use crate::validate::check_header;
use iceoryx2::prelude::ZeroCopySend;

/// Bytes of a request's argument (a built-in scenario name or a file path).
pub const ARG_BYTES: usize = 256;
/// Bytes of a response's or an event's message.
pub const MESSAGE_BYTES: usize = 240;
/// Bytes of a name (state, fault, event kind, law).
pub const NAME_BYTES: usize = 32;
/// Bytes of a request's origin (who asked from another host, through a bridge).
pub const ORIGIN_BYTES: usize = 128;

/// Fixed-size NUL-padded UTF-8 text.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
pub struct Text<const N: usize> {
    bytes: [u8; N],
}

impl<const N: usize> Text<N> {
    /// Empty text.
    pub const fn empty() -> Self {
        Self { bytes: [0; N] }
    }

    /// `s`, cut at a character boundary to fit `N` bytes.
    pub fn new(s: &str) -> Self {
        let mut bytes = [0u8; N];
        let mut end = s.len().min(N);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        bytes[..end].copy_from_slice(&s.as_bytes()[..end]);
        Self { bytes }
    }

    /// The text, or `None` if it is not UTF-8 (a corrupted frame).
    pub fn as_str(&self) -> Option<&str> {
        let end = self.bytes.iter().position(|&b| b == 0).unwrap_or(N);
        std::str::from_utf8(&self.bytes[..end]).ok()
    }

    /// The text, or "" for one that is not UTF-8.
    pub fn or_empty(&self) -> &str {
        self.as_str().unwrap_or("")
    }
}

/// What a [`ControlRequest`] asks for.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RequestKind {
    /// The daemon's state; changes nothing.
    Status = 1,
    /// Track a trajectory (`trajectory`), optionally with another law (`law`).
    Start = 2,
    /// Hold the arm where it is with the hold law.
    Hold = 3,
    /// The operator's stop: a controlled stop, then the brake, latched.
    Stop = 4,
    /// Release a latched stop (the arm then holds where it is).
    Rearm = 5,
}

impl RequestKind {
    /// Decodes the raw field.
    pub fn from_raw(raw: u32) -> Option<Self> {
        match raw {
            1 => Some(Self::Status),
            2 => Some(Self::Start),
            3 => Some(Self::Hold),
            4 => Some(Self::Stop),
            5 => Some(Self::Rearm),
            _ => None,
        }
    }

    /// The request's name on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Status => "status",
            Self::Start => "start",
            Self::Hold => "hold",
            Self::Stop => "stop",
            Self::Rearm => "rearm",
        }
    }

    /// The kind a command-line name stands for.
    pub fn parse(name: &str) -> Option<Self> {
        [
            Self::Status,
            Self::Start,
            Self::Hold,
            Self::Stop,
            Self::Rearm,
        ]
        .into_iter()
        .find(|k| k.as_str() == name)
    }
}

/// One request to an arm's controller (`hil/<arm>/control`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
pub struct ControlRequest {
    pub header: FrameHeader,
    /// [`RequestKind`] as `u32`.
    pub kind: u32,
    pub _pad: u32,
    /// `start`: where the trajectory comes from: a built-in scenario's name or a scenario file.
    pub trajectory: Text<ARG_BYTES>,
    /// `start`: where the law comes from (its `[controller] law` and `[law]`), same forms;
    /// empty: the daemon's own law.
    pub law: Text<ARG_BYTES>,
    /// Who asked, for a request that came from another host through `armloop bridge` (the
    /// requester's TLS certificate name and what it says of itself); empty for a local tool.
    /// The controller logs every request with an origin as a `remote_request` event.
    pub origin: Text<ORIGIN_BYTES>,
}

impl ControlRequest {
    /// A request of `kind` with empty arguments.
    pub fn new(kind: RequestKind) -> Self {
        Self {
            header: FrameHeader::new(),
            kind: kind as u32,
            _pad: 0,
            trajectory: Text::empty(),
            law: Text::empty(),
            origin: Text::empty(),
        }
    }

    /// Rejects a wrong protocol version, sequence 0, an unknown kind and text that is not UTF-8.
    pub fn validate(&self) -> Result<RequestKind, FrameError> {
        check_header(&self.header)?;
        let kind = RequestKind::from_raw(self.kind).ok_or(FrameError::UnknownValue {
            field: "kind",
            value: self.kind,
        })?;
        if self.trajectory.as_str().is_none() {
            return Err(FrameError::NotText {
                field: "trajectory",
            });
        }
        if self.law.as_str().is_none() {
            return Err(FrameError::NotText { field: "law" });
        }
        if self.origin.as_str().is_none() {
            return Err(FrameError::NotText { field: "origin" });
        }
        Ok(kind)
    }
}

/// Where a service-mode controller is ([`StatusFrame::state`], [`ControlResponse::state`]).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ServiceState {
    /// Idle: every command is BRAKE; no fault (the state it starts in).
    Braked = 1,
    /// Holding the arm where it was with the hold law.
    Holding = 2,
    /// Moving to a trajectory's start with the homing law.
    Approaching = 3,
    /// Tracking a trajectory.
    Running = 4,
    /// A fault (or the operator's stop) latched; the controlled stop holds before it brakes.
    Stopping = 5,
    /// A fault (or the operator's stop) latched and the arm is braked; waits for `rearm`.
    Faulted = 6,
}

impl ServiceState {
    /// Decodes the raw field.
    pub fn from_raw(raw: u32) -> Option<Self> {
        match raw {
            1 => Some(Self::Braked),
            2 => Some(Self::Holding),
            3 => Some(Self::Approaching),
            4 => Some(Self::Running),
            5 => Some(Self::Stopping),
            6 => Some(Self::Faulted),
            _ => None,
        }
    }

    /// The state's name in messages and tools.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Braked => "braked",
            Self::Holding => "holding",
            Self::Approaching => "approaching",
            Self::Running => "running",
            Self::Stopping => "stopping",
            Self::Faulted => "faulted",
        }
    }
}

/// The answer to one [`ControlRequest`].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
pub struct ControlResponse {
    pub header: FrameHeader,
    /// 1: done (or, for `status`, answered); 0: refused, nothing changed.
    pub accepted: u32,
    /// [`ServiceState`] after the request, as `u32`.
    pub state: u32,
    /// The latched fault's name ("" when none).
    pub fault: Text<NAME_BYTES>,
    /// Why it was refused, or what was done, for a person (one line).
    pub message: Text<MESSAGE_BYTES>,
}

impl ControlResponse {
    /// A response with everything empty.
    pub fn new() -> Self {
        Self {
            header: FrameHeader::new(),
            accepted: 0,
            state: 0,
            fault: Text::empty(),
            message: Text::empty(),
        }
    }

    /// Rejects a wrong protocol version, sequence 0 and an unknown state.
    pub fn validate(&self) -> Result<ServiceState, FrameError> {
        check_header(&self.header)?;
        ServiceState::from_raw(self.state).ok_or(FrameError::UnknownValue {
            field: "state",
            value: self.state,
        })
    }
}

impl Default for ControlResponse {
    fn default() -> Self {
        Self::new()
    }
}

/// The state of a service-mode controller, published a few times a second.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
pub struct StatusFrame {
    pub header: FrameHeader,
    /// [`ServiceState`] as `u32`.
    pub state: u32,
    /// 1 while the plant's process is alive (as the controller's peer watch sees it).
    pub plant_alive: u32,
    /// The latched fault's name ("" when none).
    pub fault: Text<NAME_BYTES>,
    /// The law running now.
    pub law: Text<NAME_BYTES>,
    /// Time since the controller's loop started (ns).
    pub uptime_ns: u64,
    /// The loop's period (ns).
    pub period_ns: u64,
    /// Cycles run.
    pub cycles: u64,
    /// Releases that missed their deadline (skipped ones included).
    pub deadline_misses: u64,
    /// Sensor frames missing from the sequence, since the daemon started.
    pub frames_lost: u64,
    /// The newest sensor frame's joint angles (rad) and estimated rates (rad/s).
    pub q: [f64; 2],
    pub dq: [f64; 2],
}

impl StatusFrame {
    /// A frame with a current-version header and every value zero.
    pub fn zeroed() -> Self {
        Self {
            header: FrameHeader::new(),
            state: 0,
            plant_alive: 0,
            fault: Text::empty(),
            law: Text::empty(),
            uptime_ns: 0,
            period_ns: 0,
            cycles: 0,
            deadline_misses: 0,
            frames_lost: 0,
            q: [0.0; 2],
            dq: [0.0; 2],
        }
    }

    /// Rejects a wrong protocol version, sequence 0, an unknown state and NaN/Inf angles.
    pub fn validate(&self) -> Result<ServiceState, FrameError> {
        check_header(&self.header)?;
        for v in self.q.iter().chain(self.dq.iter()) {
            if !v.is_finite() {
                return Err(FrameError::NonFinite { field: "q/dq" });
            }
        }
        ServiceState::from_raw(self.state).ok_or(FrameError::UnknownValue {
            field: "state",
            value: self.state,
        })
    }
}

/// One safety or operator event (`hil/<arm>/events`); `header.sample_time_ns` is when it
/// happened (CLOCK_MONOTONIC).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
pub struct EventFrame {
    pub header: FrameHeader,
    /// Who saw it (`controller`, `driver`, `operator`).
    pub source: Text<NAME_BYTES>,
    /// What happened (the event's stable name, e.g. `operator_stop`, `rearmed`).
    pub kind: Text<NAME_BYTES>,
    /// Why, for a person.
    pub reason: Text<MESSAGE_BYTES>,
    /// A number that goes with the reason, or 0.
    pub value: f64,
}

impl EventFrame {
    /// An event frame with a current-version header and empty text.
    pub fn zeroed() -> Self {
        Self {
            header: FrameHeader::new(),
            source: Text::empty(),
            kind: Text::empty(),
            reason: Text::empty(),
            value: 0.0,
        }
    }

    /// Rejects a wrong protocol version, sequence 0 and text that is not UTF-8.
    pub fn validate(&self) -> Result<(), FrameError> {
        check_header(&self.header)?;
        if self.kind.as_str().is_none() || self.reason.as_str().is_none() {
            return Err(FrameError::NotText {
                field: "kind/reason",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_round_trips_and_cuts_at_a_character_boundary() {
        let t = Text::<8>::new("hold");
        assert_eq!(t.as_str(), Some("hold"));
        let cut = Text::<4>::new("abcé");
        assert_eq!(cut.as_str(), Some("abc"));
        let mut bad = Text::<4>::new("ab");
        bad.bytes[0] = 0xff;
        assert_eq!(bad.as_str(), None);
    }

    #[test]
    fn requests_are_validated() {
        let mut r = ControlRequest::new(RequestKind::Start);
        assert_eq!(r.validate(), Err(FrameError::ZeroSequence));
        r.header.sequence = 1;
        assert_eq!(r.validate(), Ok(RequestKind::Start));
        r.kind = 99;
        assert!(matches!(
            r.validate(),
            Err(FrameError::UnknownValue { field: "kind", .. })
        ));
        assert_eq!(RequestKind::parse("rearm"), Some(RequestKind::Rearm));
        assert_eq!(RequestKind::parse("launch"), None);
    }

    #[test]
    fn frames_are_8_byte_aligned() {
        for (size, align) in [
            (
                std::mem::size_of::<ControlRequest>(),
                std::mem::align_of::<ControlRequest>(),
            ),
            (
                std::mem::size_of::<StatusFrame>(),
                std::mem::align_of::<StatusFrame>(),
            ),
            (
                std::mem::size_of::<EventFrame>(),
                std::mem::align_of::<EventFrame>(),
            ),
        ] {
            assert_eq!(size % 8, 0);
            assert_eq!(align, 8);
        }
    }
}
