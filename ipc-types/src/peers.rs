//! Who else is on an arm's channels: the live armloop nodes, and clean-up of dead ones
//! (a peer killed with SIGKILL leaves its node and shared memory behind).

use crate::service::armloop_config;
use iceoryx2::node::{Node, NodeState, NodeView};
use iceoryx2::prelude::{ipc, CallbackProgression};

/// One armloop process's node as seen from outside.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PeerNode {
    /// `role/arm`, e.g. `controller/arm0`.
    pub name: String,
    /// Its process id.
    pub pid: i32,
    /// False for a dead node whose resources have not been cleaned yet.
    pub alive: bool,
}

impl PeerNode {
    /// The role part of the name (`controller`, `plant-emulator`, ...).
    pub fn role(&self) -> &str {
        self.name.split('/').next().unwrap_or("")
    }
    /// The arm part of the name.
    pub fn arm(&self) -> &str {
        self.name.split('/').nth(1).unwrap_or("")
    }
}

/// Every armloop node under this process's root (alive or dead), from iceoryx2's node
/// registry; none if the root setting is unusable (creating a node reports why).
pub fn list_nodes() -> Vec<PeerNode> {
    let mut out = Vec::new();
    let Ok(config) = armloop_config() else {
        return out;
    };
    let _ = Node::<ipc::Service>::list(&config, |state| {
        let (view_details, alive) = match &state {
            NodeState::Alive(v) => (v.details().clone(), true),
            NodeState::Dead(v) => (v.details().clone(), false),
            _ => (None, false),
        };
        if let Some(d) = view_details {
            out.push(PeerNode {
                name: d.name().to_string(),
                pid: d.process_id().value(),
                alive,
            });
        }
        CallbackProgression::Continue
    });
    out
}

/// The live nodes serving `arm` in `role` (other than this process).
pub fn live_peers(arm: &str, role: &str) -> Vec<PeerNode> {
    let me = std::process::id() as i32;
    list_nodes()
        .into_iter()
        .filter(|p| p.alive && p.arm() == arm && p.role() == role && p.pid != me)
        .collect()
}

/// Removes the resources of every dead armloop node. Returns (cleaned, failed).
pub fn cleanup_dead_nodes() -> (u64, u64) {
    let (mut cleaned, mut failed) = (0u64, 0u64);
    let Ok(config) = armloop_config() else {
        return (cleaned, failed);
    };
    let _ = Node::<ipc::Service>::list(&config, |state| {
        if let NodeState::Dead(view) = state {
            match view.try_remove_stale_resources() {
                Ok(_) => cleaned += 1,
                Err(_) => failed += 1,
            }
        }
        CallbackProgression::Continue
    });
    (cleaned, failed)
}
