//! `controller`: the real-time control daemon of one arm.

use armloop_rt::alloc_guard::CountingAllocator;
use clap::Parser;
use controller::runtime::{run_controller_with, FaultInjection};
use controller::ControllerError;
use scenarios::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[derive(Parser)]
#[command(
    name = "controller",
    version,
    about = "Hard-periodic controller of a 2-DOF arm over iceoryx2"
)]
struct Cli {
    /// Scenario file (default: the built-in default scenario).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Run folder for telemetry.csv and controller-report.json.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Release a brake the plant latched under a previous controller (explicit re-arm).
    #[arg(long)]
    rearm: bool,
    /// Fault injection: from this cycle on, send commands with a NaN torque.
    #[arg(long, hide = true)]
    inject_nan_command_after: Option<u64>,
}

fn run(cli: Cli) -> Result<bool, ControllerError> {
    let (scenario, file) = match &cli.scenario {
        Some(p) => (Scenario::load(p)?, p.display().to_string()),
        None => (
            Scenario::builtin(scenarios::DEFAULT_SCENARIO)?,
            format!("builtin:{}", scenarios::DEFAULT_SCENARIO),
        ),
    };
    let stop = armloop_rt::install_termination_flag()?;
    let inject = FaultInjection {
        nan_command_after_cycles: cli.inject_nan_command_after,
        rearm: cli.rearm,
    };
    let report = run_controller_with(&scenario, &file, cli.out.as_deref(), &stop, &inject)?;
    if let Some(dir) = &cli.out {
        let path = dir.join("controller-report.json");
        let text = serde_json::to_string_pretty(&report).map_err(|e| ControllerError::Output {
            file: path.display().to_string(),
            reason: e.to_string(),
        })?;
        std::fs::write(&path, text).map_err(|e| ControllerError::Output {
            file: path.display().to_string(),
            reason: e.to_string(),
        })?;
    }
    if let Some(fault) = &report.safety.fault {
        eprintln!("controller: run ended on a latched safety fault: {fault}");
        return Ok(false);
    }
    Ok(true)
}

fn main() -> ExitCode {
    armloop_rt::alloc_guard::abort_on_rt_heap_allocation(
        std::env::var_os("ARMLOOP_ABORT_ON_RT_ALLOC").is_some(),
    );
    match run(Cli::parse()) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(3),
        Err(e) => {
            eprintln!("controller: error: {e}");
            ExitCode::from(2)
        }
    }
}
