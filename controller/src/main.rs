//! `controller`: the real-time control daemon of one arm.

use armloop_rt::alloc_guard::CountingAllocator;
use clap::Parser;
use controller::runtime::{run_controller_service, run_controller_with, FaultInjection, PanicSite};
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
    /// Service mode: run until SIGINT/SIGTERM, start braked, take requests on
    /// `hil/<arm>/control` (README, Service mode).
    #[arg(long, conflicts_with = "rearm")]
    service: bool,
    /// Fault injection: from this cycle on, send commands with a NaN torque.
    #[arg(long, hide = true)]
    inject_nan_command_after: Option<u64>,
    /// Fault injection: panic once this many cycles ran (where `--inject-panic-in` says).
    #[arg(long, hide = true)]
    inject_panic_after: Option<u64>,
    /// Fault injection: where the panic happens (`loop`: the real-time loop; `thread`: a
    /// thread of its own).
    #[arg(long, hide = true, value_enum, default_value_t = PanicSite::Loop)]
    inject_panic_in: PanicSite,
    /// Fault injection: once this many cycles ran, the loop thread alone stalls for
    /// `--inject-stall-ms` (systemd watchdog tests).
    #[arg(long, hide = true)]
    inject_stall_after: Option<u64>,
    /// Fault injection: how long the stall of `--inject-stall-after` lasts (ms).
    #[arg(long, hide = true, default_value_t = 5000)]
    inject_stall_ms: u64,
}

/// The exit code of a controller that panicked (and sent BRAKE on its way out).
const EXIT_PANICKED: u8 = 4;

fn run(cli: Cli) -> Result<bool, ControllerError> {
    controller::report::process_started();
    let (scenario, file) = match &cli.scenario {
        Some(p) => (Scenario::load(p)?, p.display().to_string()),
        None => (
            Scenario::builtin(scenarios::DEFAULT_SCENARIO)?,
            format!("builtin:{}", scenarios::DEFAULT_SCENARIO),
        ),
    };
    let stop = armloop_rt::install_termination_flag()?;
    // A panic on any thread raises `stop`: the loop leaves through its brake commands.
    armloop_rt::install_panic_guard("controller", &stop);
    // Before any real-time set-up: the notifier thread stays SCHED_OTHER and unpinned.
    let _notify = armloop_rt::notify::start("controller", &stop)?;
    let inject = FaultInjection {
        nan_command_after_cycles: cli.inject_nan_command_after,
        rearm: cli.rearm,
        panic_after_cycles: cli.inject_panic_after,
        panic_in: cli.inject_panic_in,
        stall_after_cycles: cli.inject_stall_after,
        stall_ms: cli.inject_stall_ms,
    };
    let report = if cli.service {
        run_controller_service(&scenario, &file, cli.out.as_deref(), &stop, &inject)?
    } else {
        run_controller_with(&scenario, &file, cli.out.as_deref(), &stop, &inject)?
    };
    if let Some(dir) = &cli.out {
        let path = dir.join(controller::live_report::REPORT_FILE);
        armloop_rt::write_json_atomic(&path, &report).map_err(|e| ControllerError::Output {
            file: path.display().to_string(),
            reason: e.to_string(),
        })?;
    }
    // A service ends on SIGINT/SIGTERM; a fault it latched was the operator's to re-arm.
    if let (Some(fault), false) = (&report.safety.fault, cli.service) {
        eprintln!("controller: run ended on a latched safety fault: {fault}");
        return Ok(false);
    }
    Ok(true)
}

fn main() -> ExitCode {
    armloop_rt::alloc_guard::abort_on_rt_heap_allocation(
        std::env::var_os("ARMLOOP_ABORT_ON_RT_ALLOC").is_some(),
    );
    let cli = Cli::parse();
    let result = std::panic::catch_unwind(|| run(cli));
    if armloop_rt::panicked() {
        // The panic hook printed what and where; the loop (or the unwinding) sent BRAKE.
        if let Ok(Err(e)) = &result {
            eprintln!("controller: {e}");
        }
        eprintln!("controller: exiting after a panic; the arm was sent BRAKE");
        return ExitCode::from(EXIT_PANICKED);
    }
    match result {
        Ok(Ok(true)) => ExitCode::SUCCESS,
        Ok(Ok(false)) => ExitCode::from(3),
        Ok(Err(e)) => {
            eprintln!("controller: error: {e}");
            ExitCode::from(2)
        }
        Err(_) => ExitCode::from(EXIT_PANICKED),
    }
}
