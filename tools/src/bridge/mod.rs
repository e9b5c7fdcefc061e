//! `armloop bridge`: the non-real-time process of a host that subscribes to every live arm's
//! telemetry, events and status on iceoryx2 and publishes them on zenoh (README, Across
//! machines). `encoding` is the one implementation of the wire formats, which the remote
//! views decode too.

pub mod encoding;
