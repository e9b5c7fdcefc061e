//! The remote monitor's frames: one zenoh client session to a bridge (crate::fleet), the
//! fleet's arms from their status and the hosts' summaries, and per followed arm a subscriber
//! on its telemetry batches, decoded by the bridge's own code (crate::bridge::encoding) into
//! the same `ArmView` the local monitor fills. Nothing here touches iceoryx2: a remote view
//! needs no access to the arm's host's shared memory.

use super::arm_view::{ArmView, EventView, StatusView};
use super::error::MonitorError;
use crate::bridge::encoding::{self as wire, Stream, WireStatus};
use crate::fleet::arms::{labels, ArmId, ArmWanted, Discovery};
use crate::fleet::{session, FleetError, TlsFiles};
use std::time::Duration;
use zenoh::handlers::{RingChannel, RingChannelHandler};
use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;
use zenoh::Wait;

/// How long to wait for an arm to show up through the bridge (its status comes at 5 Hz).
pub const ARM_WAIT: Duration = Duration::from_secs(5);
/// After the first arm showed up, how long to listen for the others (a summary about once a
/// second lists every arm of its host).
const SETTLE: Duration = Duration::from_millis(1200);
/// Telemetry batches a subscriber holds between two drains (the newest kept). The bridge
/// sends a batch per drain of its own subscriber: at one per ms this is 4 s.
const TELEMETRY_RING: usize = 4096;

/// A bridge's fleet, through one client session.
pub struct ZenohSource {
    session: zenoh::Session,
    discovery: Discovery,
    endpoint: String,
}

impl ZenohSource {
    /// Opens a client session to `endpoint` and subscribes to the fleet's status, summaries
    /// and events (with `tls`, as that certificate); an endpoint not reached within
    /// [`session::CONNECT_TIMEOUT`] is an error.
    pub fn connect(endpoint: &str, tls: Option<&TlsFiles>) -> Result<Self, MonitorError> {
        let session = session::open_client(endpoint, session::CONNECT_TIMEOUT, tls)?;
        let discovery = Discovery::new(&session, endpoint)?;
        Ok(Self {
            session,
            discovery,
            endpoint: endpoint.to_string(),
        })
    }

    /// The endpoint of the session.
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// Labels (`host/arm`) of the live arms.
    pub fn live_arms(&mut self) -> Vec<String> {
        self.discovery.drain();
        self.discovery.live().iter().map(ArmId::label).collect()
    }

    /// The label of the arm `given` (`ARM` or `HOST/ARM`) once it is seen; an arm not seen
    /// within [`ARM_WAIT`], or one name on several hosts, is an error.
    pub fn require_live(&mut self, given: &str) -> Result<String, MonitorError> {
        let wanted = ArmWanted::parse(given)?;
        let (live, found) = self
            .discovery
            .wait_for(ARM_WAIT, |arms| arms.iter().any(|a| wanted.matches(a)));
        if !found {
            return Err(FleetError::NotSeen {
                arm: given.to_string(),
                endpoint: self.endpoint.clone(),
                waited_s: ARM_WAIT.as_secs_f64(),
                seen: labels(&live),
            }
            .into());
        }
        if wanted.host.is_none() {
            // Other hosts' arms of that name may come a moment later.
            let (live, _) = self.discovery.wait_for(SETTLE, |_| false);
            let matching: Vec<ArmId> = live.into_iter().filter(|a| wanted.matches(a)).collect();
            if matching.len() > 1 {
                return Err(FleetError::BadArm {
                    given: given.to_string(),
                    reason: format!(
                        "it is on several hosts ({}): name one as HOST/ARM",
                        labels(&matching)
                    ),
                }
                .into());
            }
            if let Some(a) = matching.first() {
                return Ok(a.label());
            }
        }
        Ok(live
            .iter()
            .find(|a| wanted.matches(a))
            .map(ArmId::label)
            .unwrap_or_else(|| given.to_string()))
    }

    /// Every live arm once one is seen (and the others had a moment to show up); none within
    /// [`ARM_WAIT`] is an error.
    pub fn require_any(&mut self) -> Result<Vec<String>, MonitorError> {
        let (_, found) = self.discovery.wait_for(ARM_WAIT, |arms| !arms.is_empty());
        if !found {
            return Err(FleetError::NoArm {
                endpoint: self.endpoint.clone(),
                waited_s: ARM_WAIT.as_secs_f64(),
            }
            .into());
        }
        let (live, _) = self.discovery.wait_for(SETTLE, |_| false);
        Ok(live.iter().map(ArmId::label).collect())
    }

    /// Subscribes to the telemetry of the arm labelled `label` (`host/arm`).
    pub fn open(&self, label: &str) -> Result<ZenohFeed, MonitorError> {
        let id = ArmId::parse(label).ok_or_else(|| FleetError::BadArm {
            given: label.to_string(),
            reason: "a remote arm is HOST/ARM".to_string(),
        })?;
        let key = wire::selector(Some(&id.host), Some(&id.arm), Stream::Telemetry);
        let telemetry = self
            .session
            .declare_subscriber(key.clone())
            .with(RingChannel::new(TELEMETRY_RING))
            .wait()
            .map_err(|e| FleetError::Subscribe {
                key,
                endpoint: self.endpoint.clone(),
                reason: e.to_string(),
            })?;
        Ok(ZenohFeed {
            telemetry,
            fleet: std::sync::Arc::clone(&self.discovery.fleet),
            id,
            statuses_taken: 0,
        })
    }

    /// Takes the fleet's waiting status and summaries (the feeds read them from there).
    pub fn drain(&mut self) {
        self.discovery.drain();
    }
}

/// One remote arm: its telemetry subscriber, and its status and events from the fleet's.
pub struct ZenohFeed {
    telemetry: Subscriber<RingChannelHandler<Sample>>,
    fleet: std::sync::Arc<std::sync::Mutex<crate::fleet::arms::Fleet>>,
    id: ArmId,
    statuses_taken: u64,
}

/// The view of a status document (the same fields the local monitor takes from the frame).
pub fn status_view(s: &WireStatus) -> StatusView {
    StatusView {
        state: s.state.clone(),
        fault: s.fault.clone(),
        law: s.law.clone(),
        plant_alive: s.plant_alive,
        uptime_s: s.uptime_ns as f64 * 1e-9,
        period_us: s.period_ns as f64 * 1e-3,
        cycles: s.cycles,
        deadline_misses: s.deadline_misses,
        frames_lost: s.frames_lost,
    }
}

impl ZenohFeed {
    /// Takes every telemetry batch, the newest status and the events waiting into `view`;
    /// returns the telemetry frames taken. The fleet's status and summaries must have been
    /// drained (`ZenohSource::drain`) for a new status to show.
    pub fn drain(&mut self, view: &mut ArmView) -> u64 {
        let mut n = 0;
        while let Ok(Some(s)) = self.telemetry.try_recv() {
            match wire::decode_telemetry(&s.payload().to_bytes()) {
                Ok(batch) => {
                    view.gaps.add_lost(u64::from(batch.lost));
                    for f in &batch.frames {
                        view.on_remote_telemetry(&f.to_frame());
                        n += 1;
                    }
                }
                Err(_) => view.malformed += 1,
            }
        }
        let Ok(mut fleet) = self.fleet.lock() else {
            return n;
        };
        let count = fleet.status_count.get(&self.id).copied().unwrap_or(0);
        if count != self.statuses_taken {
            self.statuses_taken = count;
            if let Some((s, _)) = fleet.status.get(&self.id) {
                view.status = Some(status_view(s));
            }
        }
        if let Some(q) = fleet.events.get_mut(&self.id) {
            for a in q.drain(..) {
                view.on_event_view(EventView {
                    t_s: a.event.t_ns as f64 * 1e-9,
                    source: a.event.source,
                    kind: a.event.kind,
                    reason: a.event.reason,
                    received_t_s: a.received_ns as f64 * 1e-9,
                });
            }
        }
        n
    }
}
