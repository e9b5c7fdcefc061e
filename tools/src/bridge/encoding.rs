//! The bridge's wire formats, the one implementation of them (the bridge encodes, every remote
//! viewer decodes): the zenoh key expressions `armloop/<host>/<arm>/{telemetry,events,status}`
//! and `armloop/<host>/summary`, the versioned little-endian binary of a telemetry batch, and
//! the JSON of events, status and the host summary. The README's "Across machines" describes
//! the same layout for other languages (`tools/zenoh_subscriber.py` is written from it).

use ipc_types::{EventFrame, ServiceState, StatusFrame, TelemetryFrame};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The first chunk of every key expression.
pub const ROOT: &str = "armloop";
/// The first four bytes of a telemetry batch.
pub const TELEMETRY_MAGIC: [u8; 4] = *b"ALTM";
/// Bumped whenever the telemetry layout or meaning changes; a decoder refuses another.
pub const TELEMETRY_VERSION: u16 = 1;
/// `version` of every JSON document (events, status, summary); a decoder refuses another.
pub const JSON_VERSION: u32 = 1;
/// Bytes of the batch header: magic, version, frame size, count, lost.
pub const BATCH_HEADER_BYTES: usize = 16;
/// Bytes of one telemetry frame in a batch (version 1).
pub const FRAME_BYTES: usize = 176;
/// At most this many frames in one batch: the bridge's subscriber buffer
/// (`ipc_types::Frame::BUFFER` of telemetry), so one drain always fits one batch.
pub const MAX_BATCH_FRAMES: usize = 256;
/// What a host name may be, for messages.
pub const HOST_NAME_RULE: &str = "1-64 characters of A-Z, a-z, 0-9, '.', '_' or '-'";

/// A message that is not what this module writes.
#[derive(Debug, Error, PartialEq)]
pub enum DecodeError {
    /// The batch does not start with [`TELEMETRY_MAGIC`].
    #[error("not an armloop telemetry batch: magic {found:02x?}, expected {magic:02x?}", magic = TELEMETRY_MAGIC)]
    Magic { found: [u8; 4] },
    /// Another layout version.
    #[error("telemetry batch version {found}, this decoder reads version {v}", v = TELEMETRY_VERSION)]
    Version { found: u16 },
    /// The header's frame size is not the one of this version.
    #[error("telemetry batch frame size {found} bytes, version {v} has {n}", v = TELEMETRY_VERSION, n = FRAME_BYTES)]
    FrameSize { found: u16 },
    /// A count of 0 or more than [`MAX_BATCH_FRAMES`].
    #[error("telemetry batch of {found} frames, expected 1..={max}", max = MAX_BATCH_FRAMES)]
    Count { found: u32 },
    /// The payload is shorter or longer than its header says (a truncated batch).
    #[error("telemetry batch of {found} bytes, its header says {expected}")]
    Length { found: usize, expected: usize },
    /// A JSON document that does not parse as the expected one.
    #[error("not an armloop {what} document: {reason}")]
    Json { what: &'static str, reason: String },
    /// A JSON document of another version.
    #[error("{what} document version {found}, this decoder reads version {v}", v = JSON_VERSION)]
    JsonVersion { what: &'static str, found: u32 },
    /// A key expression that is not one of ours.
    #[error("key expression `{key}` is not armloop/<host>/<arm>/<telemetry|events|status> or armloop/<host>/summary")]
    Key { key: String },
}

/// A name that cannot be a chunk of our key expressions.
#[derive(Debug, Error, PartialEq)]
pub enum NameError {
    /// A host name outside [`HOST_NAME_RULE`].
    #[error("host name `{name}` cannot be a key-expression chunk: it must be {rule} (give one with --host)", rule = HOST_NAME_RULE)]
    Host { name: String },
    /// An arm name outside `ipc_types::ARM_NAME_RULE`.
    #[error("arm name `{name}` cannot be a key-expression chunk: it must be {rule}", rule = ipc_types::ARM_NAME_RULE)]
    Arm { name: String },
    /// A TLS certificate's common name (the requester's name in a control key) outside
    /// [`HOST_NAME_RULE`].
    #[error("certificate common name `{name}` cannot be a key-expression chunk: it must be {rule} (issue the certificate with such a CN)", rule = HOST_NAME_RULE)]
    CommonName { name: String },
}

// ---------------------------------------------------------------------------------------------
// Key expressions
// ---------------------------------------------------------------------------------------------

/// What a key expression carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// Binary telemetry batches of one arm.
    Telemetry,
    /// One JSON event per message, of one arm.
    Events,
    /// The JSON status of one arm, a few times a second.
    Status,
    /// The JSON summary of one host's arms, about once a second (no arm chunk).
    Summary,
}

impl Stream {
    /// The last chunk of the key expression.
    pub const fn suffix(self) -> &'static str {
        match self {
            Self::Telemetry => "telemetry",
            Self::Events => "events",
            Self::Status => "status",
            Self::Summary => "summary",
        }
    }
}

/// True if `host` is a valid host chunk ([`HOST_NAME_RULE`]): no `/`, `*`, `$`, `?` or `#`,
/// which zenoh gives a meaning in key expressions, and nothing a shell or a file name minds.
pub fn host_name_ok(host: &str) -> bool {
    !host.is_empty()
        && host.len() <= 64
        && host
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'.' || b == b'_' || b == b'-')
}

/// Refuses a host name outside [`HOST_NAME_RULE`].
pub fn validate_host(host: &str) -> Result<(), NameError> {
    if host_name_ok(host) {
        Ok(())
    } else {
        Err(NameError::Host {
            name: host.to_string(),
        })
    }
}

/// Refuses an arm name outside `ipc_types::ARM_NAME_RULE` (the arm's iceoryx2 rule, which is
/// also a valid key-expression chunk).
pub fn validate_arm(arm: &str) -> Result<(), NameError> {
    if ipc_types::arm_name_ok(arm) {
        Ok(())
    } else {
        Err(NameError::Arm {
            name: arm.to_string(),
        })
    }
}

/// `armloop/<host>/<arm>/<stream>` for an arm's stream (`arm` is ignored for
/// [`Stream::Summary`], whose key is `armloop/<host>/summary`).
pub fn key(host: &str, arm: &str, stream: Stream) -> Result<String, NameError> {
    validate_host(host)?;
    if stream == Stream::Summary {
        return Ok(format!("{ROOT}/{host}/summary"));
    }
    validate_arm(arm)?;
    Ok(format!("{ROOT}/{host}/{arm}/{}", stream.suffix()))
}

/// A selector for subscribers: `None` for host or arm is the wildcard `*` (every host, every
/// arm), e.g. `armloop/*/zb1/telemetry` or `armloop/*/summary`.
pub fn selector(host: Option<&str>, arm: Option<&str>, stream: Stream) -> String {
    let host = host.unwrap_or("*");
    match stream {
        Stream::Summary => format!("{ROOT}/{host}/summary"),
        s => format!("{ROOT}/{host}/{}/{}", arm.unwrap_or("*"), s.suffix()),
    }
}

/// A parsed key expression: the host, the arm (`None` for a summary) and the stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Key {
    pub host: String,
    pub arm: Option<String>,
    pub stream: Stream,
}

/// Parses a key expression [`key`] builds.
pub fn parse_key(key: &str) -> Result<Key, DecodeError> {
    let bad = || DecodeError::Key {
        key: key.to_string(),
    };
    let chunks: Vec<&str> = key.split('/').collect();
    match chunks.as_slice() {
        [ROOT, host, "summary"] if host_name_ok(host) => Ok(Key {
            host: host.to_string(),
            arm: None,
            stream: Stream::Summary,
        }),
        [ROOT, host, arm, kind] if host_name_ok(host) && ipc_types::arm_name_ok(arm) => {
            let stream = match *kind {
                "telemetry" => Stream::Telemetry,
                "events" => Stream::Events,
                "status" => Stream::Status,
                _ => return Err(bad()),
            };
            Ok(Key {
                host: host.to_string(),
                arm: Some(arm.to_string()),
                stream,
            })
        }
        _ => Err(bad()),
    }
}

/// This machine's host name (`gethostname(2)`), checked as a key-expression chunk.
pub fn local_host_name() -> Result<String, NameError> {
    let mut buf = [0u8; 256];
    // SAFETY: gethostname writes at most buf.len() bytes into the buffer we own.
    let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    let name = if rc == 0 {
        String::from_utf8_lossy(&buf[..end]).into_owned()
    } else {
        String::new()
    };
    validate_host(&name)?;
    Ok(name)
}

// ---------------------------------------------------------------------------------------------
// Telemetry: a versioned little-endian batch
// ---------------------------------------------------------------------------------------------

/// One controller cycle as the bridge sends it: every column of `telemetry.csv` (the latencies
/// in integer ns, as the frame holds them; the CSV's µs are `ns / 1000`), plus the telemetry
/// frame's own sequence number and the cycle's release time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireTelemetry {
    /// Sequence number of the telemetry frame on `hil/<arm>/telemetry` (gaps: frames the
    /// bridge skipped by decimation or lost).
    pub sequence: u64,
    pub cycle: u64,
    /// Release time of the cycle (ns, CLOCK_MONOTONIC of the arm's host).
    pub release_ns: u64,
    pub wakeup_latency_ns: u64,
    pub execution_ns: u64,
    pub sensor_to_command_ns: u64,
    pub round_trip_ns: u64,
    pub sensor_seq: u64,
    pub sensor_status: u32,
    pub command_flags: u32,
    pub t_s: f64,
    pub q: [f64; 2],
    pub dq: [f64; 2],
    pub q_ref: [f64; 2],
    pub x: [f64; 2],
    pub x_ref: [f64; 2],
    pub tau: [f64; 2],
}

impl From<&TelemetryFrame> for WireTelemetry {
    fn from(f: &TelemetryFrame) -> Self {
        Self {
            sequence: f.header.sequence,
            cycle: f.cycle,
            release_ns: f.release_ns,
            wakeup_latency_ns: f.wakeup_latency_ns,
            execution_ns: f.execution_ns,
            sensor_to_command_ns: f.sensor_to_command_ns,
            round_trip_ns: f.round_trip_ns,
            sensor_seq: f.sensor_sequence,
            sensor_status: f.sensor_status,
            command_flags: f.command_flags,
            t_s: f.t_s,
            q: f.q,
            dq: f.dq,
            q_ref: f.q_ref,
            x: f.x,
            x_ref: f.x_ref,
            tau: f.tau,
        }
    }
}

impl WireTelemetry {
    /// The frame as a `TelemetryFrame` (header fields the wire does not carry are zero), so
    /// that a remote view can use the local one's code.
    pub fn to_frame(&self) -> TelemetryFrame {
        let mut f = TelemetryFrame::zeroed();
        f.header.sequence = self.sequence;
        f.cycle = self.cycle;
        f.release_ns = self.release_ns;
        f.wakeup_latency_ns = self.wakeup_latency_ns;
        f.execution_ns = self.execution_ns;
        f.sensor_to_command_ns = self.sensor_to_command_ns;
        f.round_trip_ns = self.round_trip_ns;
        f.sensor_sequence = self.sensor_seq;
        f.sensor_status = self.sensor_status;
        f.command_flags = self.command_flags;
        f.t_s = self.t_s;
        f.q = self.q;
        f.dq = self.dq;
        f.q_ref = self.q_ref;
        f.x = self.x;
        f.x_ref = self.x_ref;
        f.tau = self.tau;
        f
    }

    fn write(&self, out: &mut Vec<u8>) {
        for v in [
            self.sequence,
            self.cycle,
            self.release_ns,
            self.wakeup_latency_ns,
            self.execution_ns,
            self.sensor_to_command_ns,
            self.round_trip_ns,
            self.sensor_seq,
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.sensor_status.to_le_bytes());
        out.extend_from_slice(&self.command_flags.to_le_bytes());
        out.extend_from_slice(&self.t_s.to_le_bytes());
        for pair in [self.q, self.dq, self.q_ref, self.x, self.x_ref, self.tau] {
            for v in pair {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }

    /// Reads one frame from exactly [`FRAME_BYTES`] bytes.
    fn read(b: &[u8]) -> Self {
        let u64_at = |o: usize| u64::from_le_bytes(arr8(&b[o..o + 8]));
        let u32_at = |o: usize| u32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
        let f64_at = |o: usize| f64::from_le_bytes(arr8(&b[o..o + 8]));
        let pair = |o: usize| [f64_at(o), f64_at(o + 8)];
        Self {
            sequence: u64_at(0),
            cycle: u64_at(8),
            release_ns: u64_at(16),
            wakeup_latency_ns: u64_at(24),
            execution_ns: u64_at(32),
            sensor_to_command_ns: u64_at(40),
            round_trip_ns: u64_at(48),
            sensor_seq: u64_at(56),
            sensor_status: u32_at(64),
            command_flags: u32_at(68),
            t_s: f64_at(72),
            q: pair(80),
            dq: pair(96),
            q_ref: pair(112),
            x: pair(128),
            x_ref: pair(144),
            tau: pair(160),
        }
    }
}

fn arr8(b: &[u8]) -> [u8; 8] {
    let mut a = [0u8; 8];
    a.copy_from_slice(b);
    a
}

/// A decoded telemetry batch.
#[derive(Debug, Clone, PartialEq)]
pub struct TelemetryBatch {
    /// Telemetry frames the bridge's own subscriber lost (sequence gaps it did not make by
    /// decimation) since its previous batch of this arm: the bridge fell behind, not the loop.
    pub lost: u32,
    pub frames: Vec<WireTelemetry>,
}

/// Encodes up to [`MAX_BATCH_FRAMES`] frames (the caller splits longer runs; an empty slice
/// or a longer one is a caller's bug and yields `None`).
pub fn encode_telemetry(frames: &[WireTelemetry], lost: u32) -> Option<Vec<u8>> {
    if frames.is_empty() || frames.len() > MAX_BATCH_FRAMES {
        return None;
    }
    let mut out = Vec::with_capacity(BATCH_HEADER_BYTES + frames.len() * FRAME_BYTES);
    out.extend_from_slice(&TELEMETRY_MAGIC);
    out.extend_from_slice(&TELEMETRY_VERSION.to_le_bytes());
    out.extend_from_slice(&(FRAME_BYTES as u16).to_le_bytes());
    out.extend_from_slice(&(frames.len() as u32).to_le_bytes());
    out.extend_from_slice(&lost.to_le_bytes());
    for f in frames {
        f.write(&mut out);
    }
    Some(out)
}

/// Decodes a telemetry batch; refuses a wrong magic, version, frame size, count or length.
pub fn decode_telemetry(b: &[u8]) -> Result<TelemetryBatch, DecodeError> {
    if b.len() < BATCH_HEADER_BYTES {
        return Err(DecodeError::Length {
            found: b.len(),
            expected: BATCH_HEADER_BYTES,
        });
    }
    let magic = [b[0], b[1], b[2], b[3]];
    if magic != TELEMETRY_MAGIC {
        return Err(DecodeError::Magic { found: magic });
    }
    let version = u16::from_le_bytes([b[4], b[5]]);
    if version != TELEMETRY_VERSION {
        return Err(DecodeError::Version { found: version });
    }
    let frame_size = u16::from_le_bytes([b[6], b[7]]);
    if usize::from(frame_size) != FRAME_BYTES {
        return Err(DecodeError::FrameSize { found: frame_size });
    }
    let count = u32::from_le_bytes([b[8], b[9], b[10], b[11]]);
    if count == 0 || count as usize > MAX_BATCH_FRAMES {
        return Err(DecodeError::Count { found: count });
    }
    let lost = u32::from_le_bytes([b[12], b[13], b[14], b[15]]);
    let expected = BATCH_HEADER_BYTES + count as usize * FRAME_BYTES;
    if b.len() != expected {
        return Err(DecodeError::Length {
            found: b.len(),
            expected,
        });
    }
    let frames = b[BATCH_HEADER_BYTES..]
        .chunks_exact(FRAME_BYTES)
        .map(WireTelemetry::read)
        .collect();
    Ok(TelemetryBatch { lost, frames })
}

// ---------------------------------------------------------------------------------------------
// JSON: events, status, summary
// ---------------------------------------------------------------------------------------------

/// One event of an arm (`armloop/<host>/<arm>/events`), every field of `EventFrame` named.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireEvent {
    /// [`JSON_VERSION`].
    pub version: u32,
    pub host: String,
    pub arm: String,
    /// Sequence number of the event on `hil/<arm>/events` (starts at 1).
    pub sequence: u64,
    /// When it happened (ns, CLOCK_MONOTONIC of the arm's host).
    pub t_ns: u64,
    /// Process id of the daemon that published it.
    pub pid: u32,
    /// Who saw it: `controller`, `driver`, `operator`.
    pub source: String,
    /// The event's stable name: `operator_stop`, `state`, `sensor_stale`, ...
    pub kind: String,
    /// Why, for a person (for kind `state`: `braked -> running`).
    pub reason: String,
    /// A number that goes with the reason; `null` when it is not finite.
    pub value: Option<f64>,
}

impl WireEvent {
    /// The event frame of `arm` on `host`.
    pub fn from_frame(host: &str, arm: &str, f: &EventFrame) -> Self {
        Self {
            version: JSON_VERSION,
            host: host.to_string(),
            arm: arm.to_string(),
            sequence: f.header.sequence,
            t_ns: f.header.sample_time_ns,
            pid: f.header.sender_pid,
            source: f.source.or_empty().to_string(),
            kind: f.kind.or_empty().to_string(),
            reason: f.reason.or_empty().to_string(),
            value: f.value.is_finite().then_some(f.value),
        }
    }
}

/// The status of an arm (`armloop/<host>/<arm>/status`), every field of `StatusFrame` named,
/// the state as a word.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireStatus {
    /// [`JSON_VERSION`].
    pub version: u32,
    pub host: String,
    pub arm: String,
    /// Sequence number of the status frame on `hil/<arm>/status`.
    pub sequence: u64,
    /// When the controller sampled it (ns, CLOCK_MONOTONIC of the arm's host).
    pub t_ns: u64,
    /// Process id of the controller.
    pub pid: u32,
    /// `braked`, `holding`, `approaching`, `running`, `stopping` or `faulted`.
    pub state: String,
    /// The latched fault's name, "" when none.
    pub fault: String,
    /// The law running now.
    pub law: String,
    /// True while the plant's (or driver's) process is alive.
    pub plant_alive: bool,
    pub uptime_ns: u64,
    pub period_ns: u64,
    pub cycles: u64,
    /// Releases that missed their deadline (skipped ones included).
    pub deadline_misses: u64,
    /// Sensor frames missing from the sequence since the controller started.
    pub frames_lost: u64,
    /// The newest sensor frame's joint angles (rad) and estimated rates (rad/s).
    pub q: [f64; 2],
    pub dq: [f64; 2],
}

impl WireStatus {
    /// A validated status frame of `arm` on `host` (`StatusFrame::validate` refuses an unknown
    /// state and non-finite angles, so the JSON always has a word and numbers).
    pub fn from_frame(host: &str, arm: &str, f: &StatusFrame, state: ServiceState) -> Self {
        Self {
            version: JSON_VERSION,
            host: host.to_string(),
            arm: arm.to_string(),
            sequence: f.header.sequence,
            t_ns: f.header.sample_time_ns,
            pid: f.header.sender_pid,
            state: state.as_str().to_string(),
            fault: f.fault.or_empty().to_string(),
            law: f.law.or_empty().to_string(),
            plant_alive: f.plant_alive != 0,
            uptime_ns: f.uptime_ns,
            period_ns: f.period_ns,
            cycles: f.cycles,
            deadline_misses: f.deadline_misses,
            frames_lost: f.frames_lost,
            q: f.q,
            dq: f.dq,
        }
    }
}

impl WireEvent {
    /// The event as an `EventFrame` (texts cut to the frame's sizes, `null` as NaN), so that a
    /// remote view can use the local one's code.
    pub fn to_frame(&self) -> EventFrame {
        let mut f = EventFrame::zeroed();
        f.header.sequence = self.sequence;
        f.header.sample_time_ns = self.t_ns;
        f.header.sender_pid = self.pid;
        f.source = ipc_types::Text::new(&self.source);
        f.kind = ipc_types::Text::new(&self.kind);
        f.reason = ipc_types::Text::new(&self.reason);
        f.value = self.value.unwrap_or(f64::NAN);
        f
    }
}

impl WireStatus {
    /// The status as a `StatusFrame` (an unknown state word as 0, which `validate` refuses),
    /// so that a remote view can use the local one's code.
    pub fn to_frame(&self) -> StatusFrame {
        let mut f = StatusFrame::zeroed();
        f.header.sequence = self.sequence;
        f.header.sample_time_ns = self.t_ns;
        f.header.sender_pid = self.pid;
        f.state = (1..=6)
            .filter_map(ServiceState::from_raw)
            .find(|s| s.as_str() == self.state)
            .map_or(0, |s| s as u32);
        f.plant_alive = u32::from(self.plant_alive);
        f.fault = ipc_types::Text::new(&self.fault);
        f.law = ipc_types::Text::new(&self.law);
        f.uptime_ns = self.uptime_ns;
        f.period_ns = self.period_ns;
        f.cycles = self.cycles;
        f.deadline_misses = self.deadline_misses;
        f.frames_lost = self.frames_lost;
        f.q = self.q;
        f.dq = self.dq;
        f
    }
}

/// One arm in a host's summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmSummary {
    pub arm: String,
    /// The latest status's state word; `None` before a status arrived (e.g. a batch-mode
    /// controller, which publishes none).
    pub state: Option<String>,
    /// The latched fault, "" when none (or no status yet).
    pub fault: String,
    pub plant_alive: Option<bool>,
    /// The controller's uptime at its latest status (s).
    pub uptime_s: Option<f64>,
    /// The loop's rate from its period (Hz).
    pub loop_hz: Option<f64>,
    pub deadline_misses: Option<u64>,
    /// Sensor frames the controller lost (its status).
    pub frames_lost: Option<u64>,
    /// Telemetry frames the bridge received over the last second (Hz).
    pub telemetry_in_hz: f64,
    /// Telemetry frames the bridge sent over the last second (Hz): the decimated rate.
    pub telemetry_out_hz: f64,
    /// Telemetry frames the bridge's own subscriber lost since it saw the arm.
    pub telemetry_lost: u64,
}

/// The summary of one host (`armloop/<host>/summary`), about once a second.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireSummary {
    /// [`JSON_VERSION`].
    pub version: u32,
    pub host: String,
    /// The bridge's telemetry rate: `all` or the decimation rate in Hz (`"100"`).
    pub telemetry: String,
    /// Every live arm of the host, sorted by name.
    pub arms: Vec<ArmSummary>,
}

/// Encodes an event, status or summary as JSON bytes.
pub fn encode_json<T: Serialize>(doc: &T) -> Vec<u8> {
    // Serializing these plain structs (strings, numbers, options, arrays) cannot fail.
    serde_json::to_vec(doc).unwrap_or_default()
}

/// The `version` every document carries, checked before the rest is read.
#[derive(Deserialize)]
struct Versioned {
    version: u32,
}

/// Decodes a JSON document `what` of [`JSON_VERSION`] (its version checked first).
pub fn decode_json<T: for<'de> Deserialize<'de>>(
    what: &'static str,
    b: &[u8],
) -> Result<T, DecodeError> {
    let json = |e: serde_json::Error| DecodeError::Json {
        what,
        reason: e.to_string(),
    };
    let v: Versioned = serde_json::from_slice(b).map_err(json)?;
    if v.version != JSON_VERSION {
        return Err(DecodeError::JsonVersion {
            what,
            found: v.version,
        });
    }
    serde_json::from_slice(b).map_err(json)
}

/// Decodes an event document.
pub fn decode_event(b: &[u8]) -> Result<WireEvent, DecodeError> {
    decode_json("event", b)
}

/// Decodes a status document.
pub fn decode_status(b: &[u8]) -> Result<WireStatus, DecodeError> {
    decode_json("status", b)
}

/// Decodes a summary document.
pub fn decode_summary(b: &[u8]) -> Result<WireSummary, DecodeError> {
    decode_json("summary", b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ipc_types::Text;

    fn frame(k: u64) -> WireTelemetry {
        let kf = k as f64;
        WireTelemetry {
            sequence: k + 1,
            cycle: k,
            release_ns: 1_000_000 * k + 7,
            wakeup_latency_ns: 20_123 + k,
            execution_ns: 6_001,
            sensor_to_command_ns: 275_777,
            round_trip_ns: 1_016_333,
            sensor_seq: 3 * k,
            sensor_status: 0x10 | (k as u32 & 1),
            command_flags: 1,
            t_s: 0.001 * kf,
            q: [0.1 + kf, -2.5e-300],
            dq: [f64::MIN_POSITIVE, -0.0],
            q_ref: [std::f64::consts::PI, 1.0 / 3.0],
            x: [0.3, -0.2],
            x_ref: [f64::MAX, 1e-12],
            tau: [-4.25, 0.0625],
        }
    }

    fn bits(f: &WireTelemetry) -> Vec<u64> {
        let mut v = vec![f.t_s.to_bits()];
        for p in [f.q, f.dq, f.q_ref, f.x, f.x_ref, f.tau] {
            v.extend(p.iter().map(|x| x.to_bits()));
        }
        v
    }

    #[test]
    fn a_telemetry_batch_round_trips_bit_for_bit() {
        let frames: Vec<_> = (0..5).map(frame).collect();
        let b = encode_telemetry(&frames, 3).expect("a batch");
        assert_eq!(b.len(), BATCH_HEADER_BYTES + 5 * FRAME_BYTES);
        assert_eq!(&b[..4], b"ALTM");
        let d = decode_telemetry(&b).expect("decodes");
        assert_eq!(d.lost, 3);
        assert_eq!(d.frames, frames);
        for (a, b) in d.frames.iter().zip(&frames) {
            assert_eq!(bits(a), bits(b), "floats must survive bit for bit");
        }
        let one = encode_telemetry(&frames[..1], 0).unwrap();
        assert_eq!(decode_telemetry(&one).unwrap().frames, frames[..1]);
    }

    #[test]
    fn the_layout_is_the_documented_one() {
        // Offsets as in the README's table: a decoder in another language reads these.
        let f = frame(2);
        let b = encode_telemetry(&[f], 0).unwrap();
        let body = &b[BATCH_HEADER_BYTES..];
        let u64_at = |o: usize| u64::from_le_bytes(body[o..o + 8].try_into().unwrap());
        let f64_at = |o: usize| f64::from_le_bytes(body[o..o + 8].try_into().unwrap());
        assert_eq!(u16::from_le_bytes([b[4], b[5]]), 1);
        assert_eq!(u16::from_le_bytes([b[6], b[7]]), 176);
        assert_eq!(u32::from_le_bytes(b[8..12].try_into().unwrap()), 1);
        assert_eq!(u64_at(0), f.sequence);
        assert_eq!(u64_at(8), f.cycle);
        assert_eq!(u64_at(24), f.wakeup_latency_ns);
        assert_eq!(u64_at(56), f.sensor_seq);
        assert_eq!(
            u32::from_le_bytes(body[64..68].try_into().unwrap()),
            f.sensor_status
        );
        assert_eq!(f64_at(72), f.t_s);
        assert_eq!(f64_at(88), f.q[1]);
        assert_eq!(f64_at(168), f.tau[1]);
    }

    #[test]
    fn a_frame_survives_the_trip_through_telemetry_frame() {
        let f = frame(9);
        assert_eq!(WireTelemetry::from(&f.to_frame()), f);
    }

    #[test]
    fn wrong_magic_version_size_count_and_length_are_refused() {
        let good = encode_telemetry(&[frame(1), frame(2)], 0).unwrap();
        let mut b = good.clone();
        b[0] = b'X';
        assert!(matches!(
            decode_telemetry(&b),
            Err(DecodeError::Magic { .. })
        ));
        let mut b = good.clone();
        b[4] = 2;
        assert_eq!(decode_telemetry(&b), Err(DecodeError::Version { found: 2 }));
        let mut b = good.clone();
        b[6] = 175;
        assert_eq!(
            decode_telemetry(&b),
            Err(DecodeError::FrameSize { found: 175 })
        );
        let mut b = good.clone();
        b[8..12].copy_from_slice(&0u32.to_le_bytes());
        assert_eq!(decode_telemetry(&b), Err(DecodeError::Count { found: 0 }));
        // A truncated batch: one byte short, and a whole frame short.
        for cut in [1, FRAME_BYTES] {
            let b = &good[..good.len() - cut];
            assert_eq!(
                decode_telemetry(b),
                Err(DecodeError::Length {
                    found: good.len() - cut,
                    expected: good.len()
                })
            );
        }
        assert!(matches!(
            decode_telemetry(&good[..10]),
            Err(DecodeError::Length { .. })
        ));
        let mut long = good.clone();
        long.push(0);
        assert!(matches!(
            decode_telemetry(&long),
            Err(DecodeError::Length { .. })
        ));
        assert!(encode_telemetry(&[], 0).is_none());
        assert!(encode_telemetry(&vec![frame(0); MAX_BATCH_FRAMES + 1], 0).is_none());
    }

    #[test]
    fn events_and_status_round_trip_and_carry_every_field() {
        let mut e = EventFrame::zeroed();
        e.header.sequence = 4;
        e.header.sample_time_ns = 123_456_789;
        e.header.sender_pid = 77;
        e.source = Text::new("operator");
        e.kind = Text::new("operator_stop");
        e.reason = Text::new("stop requested by the operator");
        e.value = f64::NAN;
        let w = WireEvent::from_frame("hosta", "zb1", &e);
        assert_eq!(w.value, None, "a NaN travels as null");
        let b = encode_json(&w);
        let text = String::from_utf8(b.clone()).unwrap();
        for field in [
            "\"kind\":\"operator_stop\"",
            "\"source\":\"operator\"",
            "\"t_ns\":123456789",
        ] {
            assert!(text.contains(field), "{field} missing in {text}");
        }
        assert_eq!(decode_event(&b).unwrap(), w);
        let back = w.to_frame();
        assert_eq!(
            (back.kind, back.source, back.reason),
            (e.kind, e.source, e.reason)
        );
        assert_eq!(back.header.sample_time_ns, e.header.sample_time_ns);

        let mut s = StatusFrame::zeroed();
        s.header.sequence = 9;
        s.state = ServiceState::Running as u32;
        s.plant_alive = 1;
        s.law = Text::new("method1");
        s.uptime_ns = 5_000_000_000;
        s.period_ns = 1_000_000;
        s.cycles = 5000;
        s.q = [0.5, -0.25];
        let state = s.validate().unwrap_or(ServiceState::Braked);
        let w = WireStatus::from_frame("hosta", "zb1", &s, state);
        assert_eq!(w.state, "running");
        assert!(w.plant_alive);
        assert_eq!(decode_status(&encode_json(&w)).unwrap(), w);
        assert_eq!(w.to_frame().validate(), Ok(ServiceState::Running));
        assert_eq!(
            WireStatus::from_frame("hosta", "zb1", &w.to_frame(), state),
            w
        );

        let sum = WireSummary {
            version: JSON_VERSION,
            host: "hosta".into(),
            telemetry: "all".into(),
            arms: vec![ArmSummary {
                arm: "zb1".into(),
                state: None,
                fault: String::new(),
                plant_alive: None,
                uptime_s: None,
                loop_hz: Some(1000.0),
                deadline_misses: Some(2),
                frames_lost: Some(0),
                telemetry_in_hz: 1000.0,
                telemetry_out_hz: 1000.0,
                telemetry_lost: 0,
            }],
        };
        assert_eq!(decode_summary(&encode_json(&sum)).unwrap(), sum);
    }

    #[test]
    fn json_of_another_version_or_shape_is_refused() {
        assert_eq!(
            decode_event(br#"{"version":2,"kind":"x"}"#),
            Err(DecodeError::JsonVersion {
                what: "event",
                found: 2
            })
        );
        assert!(matches!(
            decode_status(br#"{"version":1,"state":"running"}"#),
            Err(DecodeError::Json { what: "status", .. })
        ));
        assert!(matches!(
            decode_summary(b"\x00\x01"),
            Err(DecodeError::Json { .. })
        ));
    }

    #[test]
    fn key_expressions_are_built_parsed_and_checked() {
        assert_eq!(
            key("hosta", "zb1", Stream::Telemetry).unwrap(),
            "armloop/hosta/zb1/telemetry"
        );
        assert_eq!(
            key("lab-2.local", "ignored", Stream::Summary).unwrap(),
            "armloop/lab-2.local/summary"
        );
        for s in [
            Stream::Telemetry,
            Stream::Events,
            Stream::Status,
            Stream::Summary,
        ] {
            let k = key("hosta", "zb1", s).unwrap();
            let p = parse_key(&k).unwrap();
            assert_eq!(p.host, "hosta");
            assert_eq!(p.stream, s);
            assert_eq!(p.arm.is_some(), s != Stream::Summary);
        }
        assert_eq!(
            selector(None, Some("zb1"), Stream::Events),
            "armloop/*/zb1/events"
        );
        assert_eq!(selector(None, None, Stream::Summary), "armloop/*/summary");
        for bad_host in [
            "",
            "a/b",
            "*",
            "h$",
            "h?",
            "h#",
            "with space",
            &"h".repeat(65),
        ] {
            assert!(
                key(bad_host, "zb1", Stream::Status).is_err(),
                "{bad_host:?}"
            );
        }
        for bad_arm in ["", "Zb1", "a/b", "**"] {
            assert!(
                key("hosta", bad_arm, Stream::Status).is_err(),
                "{bad_arm:?}"
            );
        }
        for bad in [
            "armloop/hosta/zb1/sensor",
            "armloop/hosta/zb1",
            "other/hosta/zb1/status",
            "armloop/hosta/zb1/status/x",
            "armloop/h*/zb1/status",
        ] {
            assert!(parse_key(bad).is_err(), "{bad}");
        }
    }
}
