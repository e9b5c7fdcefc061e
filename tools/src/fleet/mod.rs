//! The fleet seen through zenoh (issue 14): a client session to one bridge's endpoint and the
//! arms of every host that bridge reaches, for `armloop status --zenoh` and
//! `armloop monitor --zenoh`, and `armloop ctl --zenoh`, the one remote request (README, Across machines). Decoding is the bridge's
//! (crate::bridge::encoding); this module only subscribes and sorts by host and arm.

pub mod arms;
pub mod ctl;
pub mod error;
pub mod session;
pub mod status;
pub mod tls;

pub use arms::{ArmId, ArmWanted, Discovery};
pub use error::FleetError;
pub use session::open_client;
pub use tls::TlsFiles;
