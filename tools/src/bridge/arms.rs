//! One bridged arm: its iceoryx2 subscribers (`crate::monitor::feed::ArmFeed`, subscriber
//! only) and its zenoh publishers, what is pumped from the one to the others, and what the
//! host summary says of it.
//!
//! Why the bridge cannot affect the loop: it is the monitor's feed under another role, so the
//! argument of `monitor/feed.rs` holds word for word. Every channel is opened through
//! `ipc_types::open_service`, which refuses a service without safe overflow; with safe
//! overflow the controller's `send_copy` overwrites the oldest sample of a full subscriber
//! queue instead of waiting, so a bridge that is slow, stopped (SIGSTOP) or stuck on its
//! network only loses its own frames (counted as `telemetry_lost`), never delays a cycle. Each
//! sample is copied out and released at once, before anything is encoded or sent, so the
//! publisher's pool never waits for the bridge either. The bridge publishes nothing on
//! iceoryx2 and runs under SCHED_OTHER on no pinned CPU. zenoh runs in this process alone.

use super::decimate::{Decimator, Rate};
use super::encoding::{
    encode_json, encode_telemetry, key, ArmSummary, Stream, WireEvent, WireStatus, WireTelemetry,
    MAX_BATCH_FRAMES,
};
use super::error::BridgeError;
use super::remote_server::RemoteServer;
use crate::monitor::feed::ArmFeed;
use ipc_types::{EventFrame, StatusFrame, TelemetryFrame};
use zenoh::bytes::Encoding;
use zenoh::pubsub::Publisher;
use zenoh::qos::CongestionControl;
use zenoh::{Session, Wait};

/// The bridge's node role (`armloop-*`: a tool, not a daemon of the arm).
pub const ROLE: &str = "armloop-bridge";

/// One arm's publishers on zenoh.
struct Publishers {
    telemetry: Publisher<'static>,
    events: Publisher<'static>,
    status: Publisher<'static>,
}

/// What the bridge counts of one arm between two summaries.
#[derive(Debug, Default, Clone, Copy)]
struct Window {
    received: u64,
    sent: u64,
}

/// One live arm, bridged.
pub struct ArmLink {
    arm: String,
    host: String,
    feed: ArmFeed,
    publishers: Publishers,
    decimator: Decimator,
    /// Frames chosen since the last send, at most one batch.
    pending: Vec<WireTelemetry>,
    /// Sequence number of the last telemetry frame received (gaps are the bridge's losses).
    last_sequence: Option<u64>,
    /// Losses not yet reported in a batch, and all since the arm appeared.
    lost_unreported: u64,
    lost_total: u64,
    window: Window,
    latest_status: Option<WireStatus>,
    /// Frames refused by `validate` (a corrupted frame is not bridged).
    pub invalid_frames: u64,
    /// zenoh puts that failed (the session closed, a full queue refusing a blocking put).
    pub send_failures: u64,
    /// With `--remote-control`: the arm's remote-control server, dropped with the link when
    /// the arm goes (`super::remote_server`).
    remote: Option<RemoteServer>,
}

fn declare(
    session: &Session,
    key: String,
    encoding: Encoding,
    congestion: CongestionControl,
    express: bool,
) -> Result<Publisher<'static>, BridgeError> {
    session
        .declare_publisher(key.clone())
        .encoding(encoding)
        .congestion_control(congestion)
        .express(express)
        .wait()
        .map_err(|e| BridgeError::Publisher {
            key,
            reason: e.to_string(),
        })
}

impl ArmLink {
    /// Subscribes to `arm` on iceoryx2 and declares its publishers on zenoh. Telemetry and
    /// status drop under congestion (the next batch supersedes them); events block (an event
    /// is rare and must arrive) and are sent at once (`express`).
    /// With `remote`, the arm's remote-control server too; an arm that cannot have one (a
    /// batch run has no control service) is bridged without it, and why is said once.
    pub fn open(
        session: &Session,
        host: &str,
        arm: &str,
        rate: Rate,
        remote: bool,
    ) -> Result<Self, String> {
        let feed = ArmFeed::open_as(ROLE, arm).map_err(|e| e.to_string())?;
        let k = |s| key(host, arm, s).map_err(|e| e.to_string());
        let publishers = Publishers {
            telemetry: declare(
                session,
                k(Stream::Telemetry)?,
                Encoding::APPLICATION_OCTET_STREAM,
                CongestionControl::Drop,
                false,
            )
            .map_err(|e| e.to_string())?,
            events: declare(
                session,
                k(Stream::Events)?,
                Encoding::APPLICATION_JSON,
                CongestionControl::Block,
                true,
            )
            .map_err(|e| e.to_string())?,
            status: declare(
                session,
                k(Stream::Status)?,
                Encoding::APPLICATION_JSON,
                CongestionControl::Drop,
                false,
            )
            .map_err(|e| e.to_string())?,
        };
        let remote = if remote {
            match RemoteServer::open(session, host, arm, ROLE) {
                Ok(r) => Some(r),
                Err(e) => {
                    eprintln!("armloop bridge: arm {arm}: no remote control: {e}");
                    None
                }
            }
        } else {
            None
        };
        Ok(Self {
            arm: arm.to_string(),
            host: host.to_string(),
            feed,
            publishers,
            decimator: Decimator::new(rate),
            pending: Vec::with_capacity(MAX_BATCH_FRAMES),
            last_sequence: None,
            lost_unreported: 0,
            lost_total: 0,
            window: Window::default(),
            latest_status: None,
            invalid_frames: 0,
            send_failures: 0,
            remote,
        })
    }

    /// Drains the arm's subscribers and publishes what came: the chosen telemetry frames in
    /// batches of at most [`MAX_BATCH_FRAMES`], every valid status and event; then serves the
    /// remote requests waiting, if any.
    pub fn pump(&mut self) {
        let mut telemetry: Vec<TelemetryFrame> = Vec::new();
        let mut status: Vec<StatusFrame> = Vec::new();
        let mut events: Vec<EventFrame> = Vec::new();
        self.feed.drain_each(
            |f| telemetry.push(*f),
            |f| status.push(*f),
            |f| events.push(*f),
        );
        for f in &telemetry {
            self.on_telemetry(f);
        }
        self.flush_telemetry();
        for f in &status {
            match f.validate() {
                Ok(state) => {
                    let w = WireStatus::from_frame(&self.host, &self.arm, f, state);
                    self.put_status(&w);
                    self.latest_status = Some(w);
                }
                Err(_) => self.invalid_frames += 1,
            }
        }
        for f in &events {
            match f.validate() {
                Ok(()) => {
                    let w = WireEvent::from_frame(&self.host, &self.arm, f);
                    if self.publishers.events.put(encode_json(&w)).wait().is_err() {
                        self.send_failures += 1;
                    }
                }
                Err(_) => self.invalid_frames += 1,
            }
        }
        if let Some(r) = self.remote.as_mut() {
            r.serve();
        }
    }

    fn on_telemetry(&mut self, f: &TelemetryFrame) {
        self.window.received += 1;
        let seq = f.header.sequence;
        if let Some(last) = self.last_sequence {
            // A sequence that went back is a restarted controller, not a loss.
            if seq > last + 1 {
                self.lost_unreported += seq - last - 1;
                self.lost_total += seq - last - 1;
            }
        }
        self.last_sequence = Some(seq);
        if self.decimator.take(f.release_ns) {
            self.pending.push(WireTelemetry::from(f));
            if self.pending.len() == MAX_BATCH_FRAMES {
                self.flush_telemetry();
            }
        }
    }

    fn flush_telemetry(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        let lost = u32::try_from(self.lost_unreported).unwrap_or(u32::MAX);
        if let Some(b) = encode_telemetry(&self.pending, lost) {
            if self.publishers.telemetry.put(b).wait().is_ok() {
                self.window.sent += self.pending.len() as u64;
                self.lost_unreported = 0;
            } else {
                self.send_failures += 1;
            }
        }
        self.pending.clear();
    }

    fn put_status(&mut self, w: &WireStatus) {
        if self.publishers.status.put(encode_json(w)).wait().is_err() {
            self.send_failures += 1;
        }
    }

    /// The arm's line of the summary over the last `window_s` seconds; starts a new window.
    pub fn summary(&mut self, window_s: f64) -> ArmSummary {
        let w = std::mem::take(&mut self.window);
        let rate = |n: u64| {
            if window_s > 0.0 {
                n as f64 / window_s
            } else {
                0.0
            }
        };
        let s = self.latest_status.as_ref();
        ArmSummary {
            arm: self.arm.clone(),
            state: s.map(|s| s.state.clone()),
            fault: s.map(|s| s.fault.clone()).unwrap_or_default(),
            plant_alive: s.map(|s| s.plant_alive),
            uptime_s: s.map(|s| s.uptime_ns as f64 / 1e9),
            loop_hz: s
                .filter(|s| s.period_ns > 0)
                .map(|s| 1e9 / s.period_ns as f64),
            deadline_misses: s.map(|s| s.deadline_misses),
            frames_lost: s.map(|s| s.frames_lost),
            telemetry_in_hz: rate(w.received),
            telemetry_out_hz: rate(w.sent),
            telemetry_lost: self.lost_total,
        }
    }
}
