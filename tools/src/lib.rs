//! The `armloop` tool: the launcher/supervisor of the two daemons, run folders and summaries.

pub mod daemons;
pub mod error;
pub mod launcher;
pub mod run_dir;
pub mod summary;

pub use error::ToolError;
