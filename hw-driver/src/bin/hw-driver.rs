//! `hw-driver`: the real-hardware driver process. `hw-driver run --scenario FILE` serves the
//! arm's channels with the backend the scenario's `[hardware]` table names (Dynamixel servos
//! over a serial bus), exactly as `plant-emulator run` serves the emulated arm.

use armloop_rt::alloc_guard::CountingAllocator;
use clap::{Parser, Subcommand};
use hw_driver::daemon::{run, RunArgs};
use std::path::PathBuf;
use std::process::ExitCode;

/// Counts (and pools) the driver loop's allocations: `driver.allocations_in_loop` in
/// `hw-driver-report.json` (see `armloop_rt::alloc_guard`).
#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[derive(Parser)]
#[command(
    name = "hw-driver",
    version,
    about = "Real-hardware driver behind the hw-driver contract"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve hil/<arm>/sensor and hil/<arm>/command from real hardware until SIGINT/SIGTERM.
    Run {
        /// Scenario file with a [hardware] table (backend = "dynamixel").
        #[arg(long)]
        scenario: PathBuf,
        /// Folder for hw-driver-report.json and the .hlog files (default: no files).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Serial port (overrides [hardware] port).
        #[arg(long)]
        port: Option<String>,
        /// Torque stays off; frames are published and values printed about 5 times a second.
        #[arg(long)]
        read_only: bool,
        /// Stop after this many ticks.
        #[arg(long)]
        max_ticks: Option<u64>,
        /// Service mode (`armloop up`): the .hlog files rotate and the report is rewritten
        /// periodically, as the scenario's [output] table says.
        #[arg(long)]
        service: bool,
    },
}

fn main() -> ExitCode {
    armloop_rt::alloc_guard::abort_on_rt_heap_allocation(
        std::env::var_os("ARMLOOP_ABORT_ON_RT_ALLOC").is_some(),
    );
    let cli = Cli::parse();
    let code = match cli.command {
        Command::Run {
            scenario,
            out,
            port,
            read_only,
            max_ticks,
            service,
        } => run(&RunArgs {
            scenario,
            out,
            port,
            read_only,
            max_ticks,
            service,
        }),
    };
    ExitCode::from(code)
}
