//! The `armloop` tool: the launcher/supervisor of the two daemons, run folders and summaries.

pub mod bench;
pub mod bench_loops;
pub mod bridge;
pub mod calibrate;
pub mod chaos;
pub mod commands;
pub mod cyclictest;
pub mod daemons;
pub mod doctor;
pub mod error;
pub mod fleet;
pub mod iox2_config;
pub mod launcher;
pub mod monitor;
pub mod pingpong;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod run_dir;
pub mod service;
pub mod simulate;
pub mod soak;
pub mod summary;
pub mod units;

pub use error::ToolError;
