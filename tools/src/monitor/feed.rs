//! The monitor's (and the zenoh bridge's) only contact with an arm's loop: subscribers on
//! `hil/<arm>/telemetry`, `hil/<arm>/status` and `hil/<arm>/events`, drained into an
//! [`ArmView`] (or handed frame by frame to the bridge), and the list of live arms from
//! iceoryx2's node registry.
//!
//! Why a monitor that hangs (SIGSTOP) or dies changes nothing in the loop: every channel is
//! opened through `ipc_types::open_service`, which refuses a service whose static
//! configuration is not the agreed one, and the agreed one has safe overflow on
//! (`ipc-types/src/service.rs`). With safe overflow a publisher that finds a subscriber's
//! queue full overwrites that subscriber's oldest sample instead of waiting (iceoryx2 0.10
//! only applies its default `RetryUntilDelivered` back-pressure when safe overflow is off), so
//! the controller's `send_copy` never blocks on us; a stopped monitor only loses its own
//! frames, which it counts as missed (crate::monitor::gaps). The samples a subscriber may
//! hold are bounded by the service's configuration, which sized the publisher's pool for
//! them, so a monitor frozen while holding a sample cannot starve the publisher either; this
//! one copies each payload and releases the sample at once. A dead monitor's node is cleaned
//! by the next process that opens the service. The monitor publishes nothing and its control
//! requests go to the controller's non-real-time service thread. The bridge
//! (`crate::bridge`) opens the same subscribers through [`ArmFeed::open_as`] under its own
//! role and drains them the same way ([`ArmFeed::drain_each`]), so all of this holds for it.

use super::arm_view::ArmView;
use super::error::MonitorError;
use ipc_types::iceoryx2::node::Node;
use ipc_types::iceoryx2::port::subscriber::Subscriber;
use ipc_types::iceoryx2::prelude::ipc;
use ipc_types::{create_node, open_service, EventFrame, StatusFrame, TelemetryFrame};

/// The node role of a monitor (`armloop status` leaves `armloop-*` tools out of its list).
const ROLE: &str = "armloop-monitor";

/// The arms that have a live controller process under this root, sorted.
pub fn live_arms() -> Vec<String> {
    let mut arms: Vec<String> = ipc_types::list_nodes()
        .into_iter()
        .filter(|n| n.alive && (n.role() == "controller" || n.role() == "controller-service"))
        .map(|n| n.arm().to_string())
        .collect();
    arms.sort();
    arms.dedup();
    arms
}

/// Refuses an arm with no live controller, before any service is opened (opening would
/// otherwise create the arm's services for nobody).
pub fn require_live(arm: &str) -> Result<(), MonitorError> {
    ipc_types::validate_arm_name(arm)?;
    if live_arms().iter().any(|a| a == arm) {
        Ok(())
    } else {
        Err(MonitorError::NotLive {
            arm: arm.to_string(),
        })
    }
}

/// One arm's three subscribers.
pub struct ArmFeed {
    telemetry: Subscriber<ipc::Service, TelemetryFrame, ()>,
    status: Subscriber<ipc::Service, StatusFrame, ()>,
    events: Subscriber<ipc::Service, EventFrame, ()>,
    _node: Node<ipc::Service>,
}

impl ArmFeed {
    /// Subscribes to `arm`'s telemetry, status and events.
    pub fn open(arm: &str) -> Result<Self, MonitorError> {
        Self::open_as(ROLE, arm)
    }

    /// [`ArmFeed::open`] under the node role `role` (an `armloop-*` tool's, which `armloop
    /// status` leaves out of its list and `armloop up` does not count as using the arm).
    pub fn open_as(role: &str, arm: &str) -> Result<Self, MonitorError> {
        let node = create_node(role, arm)?;
        let subscribe = |service: &str, e: String| MonitorError::Subscribe {
            service: format!("hil/{arm}/{service}"),
            reason: e,
        };
        let telemetry = open_service::<TelemetryFrame>(&node, arm)?
            .subscriber_builder()
            .create()
            .map_err(|e| subscribe("telemetry", e.to_string()))?;
        let status = open_service::<StatusFrame>(&node, arm)?
            .subscriber_builder()
            .create()
            .map_err(|e| subscribe("status", e.to_string()))?;
        let events = open_service::<EventFrame>(&node, arm)?
            .subscriber_builder()
            .create()
            .map_err(|e| subscribe("events", e.to_string()))?;
        Ok(Self {
            telemetry,
            status,
            events,
            _node: node,
        })
    }

    /// Takes every frame waiting into `view`; returns the telemetry frames taken.
    pub fn drain(&self, view: &mut ArmView) -> u64 {
        let mut n = 0;
        let view = std::cell::RefCell::new(view);
        self.drain_each(
            |f| {
                view.borrow_mut().on_telemetry(f);
                n += 1;
            },
            |f| view.borrow_mut().on_status(f),
            |f| view.borrow_mut().on_event(f),
        );
        n
    }

    /// Takes every frame waiting, telemetry first (of the current protocol version only),
    /// then status, then events, each copied out and its sample released before the callback
    /// runs.
    pub fn drain_each(
        &self,
        mut on_telemetry: impl FnMut(&TelemetryFrame),
        mut on_status: impl FnMut(&StatusFrame),
        mut on_event: impl FnMut(&EventFrame),
    ) {
        while let Ok(Some(s)) = self.telemetry.receive() {
            let f = *s.payload();
            drop(s);
            if f.header.protocol_version == ipc_types::PROTOCOL_VERSION {
                on_telemetry(&f);
            }
        }
        while let Ok(Some(s)) = self.status.receive() {
            let f = *s.payload();
            drop(s);
            on_status(&f);
        }
        while let Ok(Some(s)) = self.events.receive() {
            let f = *s.payload();
            drop(s);
            on_event(&f);
        }
    }
}
