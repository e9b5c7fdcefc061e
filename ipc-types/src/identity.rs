//! Who published a sample, by iceoryx2's own identity (the sample header's publisher id, the
//! publisher's registered node and that node's process), not by the `sender_pid` a payload
//! claims. The controller names its command publisher [`CONTROLLER_PORT`]; the plant takes
//! commands only from a publisher so named. Within the threat model (README, Access and threat
//! model) this keeps out a misconfigured tool or a stale process on the command channel; a
//! hostile process of the daemons' own user can name its port anything and is out of scope.

use iceoryx2::identifiers::UniquePublisherId;
use iceoryx2::port::port_name::PortName;
use iceoryx2::prelude::{ipc, CallbackProgression};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use iceoryx2::service::port_factory::PortFactory as _;

/// The port name of the controller's command publisher.
pub const CONTROLLER_PORT: &str = "armloop-controller";

/// [`CONTROLLER_PORT`] as iceoryx2's port name (for `publisher_builder().name(..)`).
pub fn controller_port_name() -> PortName {
    // The literal is a valid port name (short, printable); an empty name would only make the
    // plant refuse the controller, never accept someone else.
    PortName::new(CONTROLLER_PORT).unwrap_or_else(|_| PortName::new_empty())
}

/// What iceoryx2 knows about the publisher of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sender {
    /// The process that created the publisher's node.
    pub pid: u32,
    /// The publisher is named [`CONTROLLER_PORT`].
    pub is_controller: bool,
}

/// Looks up publisher `id` among the service's registered publishers: its process and whether it
/// is the controller's port. `None` if it is no longer registered (it left). Walks iceoryx2's
/// shared-memory publisher table with a callback: no heap allocation, no lock, no system call,
/// so the driver loop may call it when a new publisher first speaks.
pub fn sender_of<F: core::fmt::Debug + iceoryx2::prelude::ZeroCopySend>(
    factory: &PortFactory<ipc::Service, F, ()>,
    id: UniquePublisherId,
) -> Option<Sender> {
    let mut found = None;
    factory.dynamic_config().list_publishers(|d| {
        if d.publisher_id == id {
            let pid = d
                .node_id
                .pid::<ipc::Service>()
                .map(|p| p.value() as u32)
                .unwrap_or(0);
            found = Some(Sender {
                pid,
                is_controller: d.publisher_name.as_str() == CONTROLLER_PORT,
            });
            CallbackProgression::Stop
        } else {
            CallbackProgression::Continue
        }
    });
    found
}
