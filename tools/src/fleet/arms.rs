//! Which arms a bridge reaches: every `armloop/<host>/<arm>/status` and `armloop/<host>/summary`
//! sample seen, by host and arm, with the newest of each and when it arrived; and every
//! event of every arm, stamped with its arrival, for the feeds to take. Key expressions and
//! payloads are decoded by the bridge's own code (crate::bridge::encoding).

use super::error::FleetError;
use crate::bridge::encoding::{self as wire, Stream, WireEvent, WireStatus, WireSummary};
use std::collections::{BTreeMap, VecDeque};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::handlers::{RingChannel, RingChannelHandler};
use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;
use zenoh::Wait;

/// An arm of the fleet: the host that publishes it and its name there.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ArmId {
    pub host: String,
    pub arm: String,
}

impl ArmId {
    /// `host/arm` as shown and as accepted on the command line.
    pub fn label(&self) -> String {
        format!("{}/{}", self.host, self.arm)
    }

    /// Parses `HOST/ARM` (a label).
    pub fn parse(label: &str) -> Option<Self> {
        let (host, arm) = label.split_once('/')?;
        (wire::host_name_ok(host) && ipc_types::arm_name_ok(arm)).then(|| Self {
            host: host.to_string(),
            arm: arm.to_string(),
        })
    }
}

/// What the command line asked for: one arm by `ARM` (on any host) or `HOST/ARM`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArmWanted {
    pub host: Option<String>,
    pub arm: String,
}

impl ArmWanted {
    /// Parses `ARM` or `HOST/ARM`.
    pub fn parse(given: &str) -> Result<Self, FleetError> {
        let (host, arm) = match given.split_once('/') {
            Some((h, a)) => (Some(h), a),
            None => (None, given),
        };
        if let Some(h) = host {
            wire::validate_host(h).map_err(|e| FleetError::BadArm {
                given: given.to_string(),
                reason: e.to_string(),
            })?;
        }
        wire::validate_arm(arm).map_err(|e| FleetError::BadArm {
            given: given.to_string(),
            reason: e.to_string(),
        })?;
        Ok(Self {
            host: host.map(str::to_string),
            arm: arm.to_string(),
        })
    }

    /// Whether `id` is the arm asked for.
    pub fn matches(&self, id: &ArmId) -> bool {
        id.arm == self.arm && self.host.as_ref().is_none_or(|h| *h == id.host)
    }
}

/// An event as it arrived: when (CLOCK_MONOTONIC of this host, ns) and what.
#[derive(Debug, Clone)]
pub struct Arrived {
    pub received_ns: u64,
    pub event: WireEvent,
}

/// What the fleet's status, summary and event subscribers found.
#[derive(Debug, Default)]
pub struct Fleet {
    /// The newest status of each arm and when it arrived.
    pub status: BTreeMap<ArmId, (WireStatus, Instant)>,
    /// Status documents received per arm (a feed takes a status when this grew).
    pub status_count: BTreeMap<ArmId, u64>,
    /// The newest summary of each host and when it arrived.
    pub summary: BTreeMap<String, (WireSummary, Instant)>,
    /// Events not yet taken by a feed, per arm (the oldest dropped past [`EVENTS_HELD`]).
    pub events: BTreeMap<ArmId, VecDeque<Arrived>>,
    /// Documents that did not decode (dropped).
    pub malformed: u64,
}

/// Events held per arm for a feed that has not taken them (a feed drains every few ms).
pub const EVENTS_HELD: usize = 256;

/// An arm counts as live while its status, or a summary listing it, arrived within this
/// (status at 5 Hz, the summary about once a second; ASSUMPTION: 3 s rides out a host stall).
pub const LIVE_FOR: Duration = Duration::from_secs(3);

/// Samples a status or summary subscriber holds between two drains (it keeps the newest).
const RING: usize = 1024;

/// The fleet's subscribers: status and summary drained by [`Discovery::drain`], events pushed
/// by a callback as they arrive (so their arrival time is the sample's, not the next drain's).
pub struct Discovery {
    status: Subscriber<RingChannelHandler<Sample>>,
    summary: Subscriber<RingChannelHandler<Sample>>,
    _events: Subscriber<()>,
    pub fleet: Arc<Mutex<Fleet>>,
    pub endpoint: String,
}

fn declare_error(endpoint: &str, key: &str, e: zenoh::Error) -> FleetError {
    FleetError::Subscribe {
        key: key.to_string(),
        endpoint: endpoint.to_string(),
        reason: e.to_string(),
    }
}

impl Discovery {
    /// Subscribes to every arm's events, then every arm's status and every host's summary.
    /// The events subscriber is declared first: once a status arrived, the bridge knows of
    /// the events subscriber too (declarations travel in order on the one session), so no
    /// event published after an arm was seen is missed.
    pub fn new(session: &zenoh::Session, endpoint: &str) -> Result<Self, FleetError> {
        let fleet = Arc::new(Mutex::new(Fleet::default()));
        let events_key = wire::selector(None, None, Stream::Events);
        let into = Arc::clone(&fleet);
        let events = session
            .declare_subscriber(events_key.clone())
            .callback(move |s: Sample| {
                let received_ns = armloop_rt::MonotonicClock::now();
                let key = wire::parse_key(s.key_expr().as_str());
                let doc = wire::decode_event(&s.payload().to_bytes());
                let Ok(mut fleet) = into.lock() else { return };
                match (key, doc) {
                    (
                        Ok(wire::Key {
                            host,
                            arm: Some(arm),
                            ..
                        }),
                        Ok(event),
                    ) => {
                        let q = fleet.events.entry(ArmId { host, arm }).or_default();
                        q.push_back(Arrived { received_ns, event });
                        while q.len() > EVENTS_HELD {
                            q.pop_front();
                        }
                    }
                    _ => fleet.malformed += 1,
                }
            })
            .wait()
            .map_err(|e| declare_error(endpoint, &events_key, e))?;
        let ring = |key: String| {
            session
                .declare_subscriber(key.clone())
                .with(RingChannel::new(RING))
                .wait()
                .map_err(|e| declare_error(endpoint, &key, e))
        };
        Ok(Self {
            status: ring(wire::selector(None, None, Stream::Status))?,
            summary: ring(wire::selector(None, None, Stream::Summary))?,
            _events: events,
            fleet,
            endpoint: endpoint.to_string(),
        })
    }

    /// Takes every status and summary waiting.
    pub fn drain(&mut self) {
        let now = Instant::now();
        let Ok(mut fleet) = self.fleet.lock() else {
            return;
        };
        while let Ok(Some(s)) = self.status.try_recv() {
            let key = wire::parse_key(s.key_expr().as_str());
            match (key, wire::decode_status(&s.payload().to_bytes())) {
                (
                    Ok(wire::Key {
                        host,
                        arm: Some(arm),
                        ..
                    }),
                    Ok(st),
                ) => {
                    let id = ArmId { host, arm };
                    *fleet.status_count.entry(id.clone()).or_default() += 1;
                    fleet.status.insert(id, (st, now));
                }
                _ => fleet.malformed += 1,
            }
        }
        while let Ok(Some(s)) = self.summary.try_recv() {
            let key = wire::parse_key(s.key_expr().as_str());
            match (key, wire::decode_summary(&s.payload().to_bytes())) {
                (
                    Ok(wire::Key {
                        host, arm: None, ..
                    }),
                    Ok(sum),
                ) => {
                    fleet.summary.insert(host, (sum, now));
                }
                _ => fleet.malformed += 1,
            }
        }
    }

    /// The live arms: a status or a summary listing them arrived within [`LIVE_FOR`].
    pub fn live(&self) -> Vec<ArmId> {
        let Ok(fleet) = self.fleet.lock() else {
            return Vec::new();
        };
        let mut out: Vec<ArmId> = fleet
            .status
            .iter()
            .filter(|(_, (_, at))| at.elapsed() < LIVE_FOR)
            .map(|(id, _)| id.clone())
            .collect();
        for (host, (sum, at)) in &fleet.summary {
            if at.elapsed() < LIVE_FOR {
                out.extend(sum.arms.iter().map(|a| ArmId {
                    host: host.clone(),
                    arm: a.arm.clone(),
                }));
            }
        }
        out.sort();
        out.dedup();
        out
    }

    /// Drains until `done` holds of the live arms or `wait` passed; returns the live arms and
    /// whether it held.
    pub fn wait_for(
        &mut self,
        wait: Duration,
        done: impl Fn(&[ArmId]) -> bool,
    ) -> (Vec<ArmId>, bool) {
        let start = Instant::now();
        loop {
            self.drain();
            let live = self.live();
            if done(&live) {
                return (live, true);
            }
            if start.elapsed() >= wait {
                return (live, false);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

/// Labels of arms, for messages.
pub fn labels(arms: &[ArmId]) -> String {
    if arms.is_empty() {
        return "none".to_string();
    }
    arms.iter().map(ArmId::label).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_and_wanted_arms() {
        let id = ArmId {
            host: "rig-a".to_string(),
            arm: "arm0".to_string(),
        };
        assert_eq!(ArmId::parse(&id.label()), Some(id.clone()));
        assert_eq!(ArmId::parse("arm0"), None);
        let w = ArmWanted::parse("arm0").unwrap();
        assert!(w.matches(&id));
        let w = ArmWanted::parse("rig-b/arm0").unwrap();
        assert!(!w.matches(&id));
        assert!(ArmWanted::parse("rig-a/arm0").unwrap().matches(&id));
        assert!(ArmWanted::parse("a/b/c").is_err());
        assert!(ArmWanted::parse("").is_err());
        assert!(ArmWanted::parse("rig/").is_err());
    }
}
