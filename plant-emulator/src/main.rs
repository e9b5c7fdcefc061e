//! `plant-emulator`: the emulated arm served on the arm's channels (`run`), the emulated
//! Dynamixel servo bus on a pty (`dxl-bus`), or the offline model check (`replay`).

use armloop_rt::alloc_guard::CountingAllocator;
use clap::{Parser, Subcommand};
use hw_driver::{run_driver_with, DriverConfig, DriverOptions, Hardware, INVALID_COMMAND_LIMIT};
use plant_emulator::fault_injection::{FaultInjector, InjectionPlan, PlantPanicSite};
use plant_emulator::report::{PlantReport, PlantTruth};
use plant_emulator::{replay, PlantError};
use scenarios::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;

/// Counts (and pools) the driver loop's allocations: `driver.allocations_in_loop` in
/// `plant-report.json` (see `armloop_rt::alloc_guard`).
#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

#[derive(Parser)]
#[command(
    name = "plant-emulator",
    version,
    about = "Emulated 2-DOF arm behind the hw-driver contract"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve hil/<arm>/sensor and hil/<arm>/command in real time until SIGINT/SIGTERM.
    Run {
        /// Scenario file (default: the built-in default scenario).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Folder for plant-report.json (default: no report file).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Stop after this many ticks.
        #[arg(long)]
        max_ticks: Option<u64>,
        /// Service mode (`armloop up`): the .hlog files rotate and plant-report.json is
        /// rewritten periodically, as the scenario's [output] table says.
        #[arg(long)]
        service: bool,
        /// Fault injection: after this many ticks the encoders report NaN.
        #[arg(long, hide = true)]
        inject_nan_sensor_after: Option<u64>,
        /// Fault injection: panic after this many ticks (where `--inject-panic-in` says).
        #[arg(long, hide = true)]
        inject_panic_after: Option<u64>,
        /// Fault injection: where the panic happens (`physics`: the plant's read on the loop
        /// thread; `thread`: a thread of its own).
        #[arg(long, hide = true, value_enum, default_value_t = PlantPanicSite::Physics)]
        inject_panic_in: PlantPanicSite,
    },
    /// Emulate a Dynamixel Protocol 2.0 bus of the scenario's servos on a pseudo-terminal,
    /// driving the emulated arm, until SIGINT/SIGTERM.
    DxlBus(plant_emulator::dxl_bus::DxlBusArgs),
    /// Integrate a torque profile offline and write the trajectory (no quantization).
    Replay {
        /// Arm parameter file (TOML).
        #[arg(long)]
        arm: PathBuf,
        /// Torque profile, header `t,tau1,tau2`.
        #[arg(long)]
        torques: PathBuf,
        /// Initial state Q1,Q2,DQ1,DQ2 (rad, rad/s).
        #[arg(long, allow_hyphen_values = true)]
        x0: String,
        /// Output trajectory, header `t,q1,q2,dq1,dq2`.
        #[arg(long)]
        out: PathBuf,
    },
}

/// The exit code of a plant that panicked (its hardware safe-stopped on the way out).
const EXIT_PANICKED: u8 = 4;

/// What `plant-emulator run` was asked.
struct RunArgs {
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
    max_ticks: Option<u64>,
    service: bool,
}

fn run(args: RunArgs, plan: InjectionPlan) -> Result<(), PlantError> {
    let started = std::time::SystemTime::now();
    let RunArgs {
        scenario,
        out,
        max_ticks,
        service,
    } = args;
    let (scenario, file, bytes) = match scenario {
        Some(p) => (
            Scenario::load(&p)?,
            p.display().to_string(),
            std::fs::read(&p).unwrap_or_default(),
        ),
        None => (
            Scenario::builtin(scenarios::DEFAULT_SCENARIO)?,
            format!("builtin:{}", scenarios::DEFAULT_SCENARIO),
            scenarios::builtin_scenario(scenarios::DEFAULT_SCENARIO)
                .unwrap_or_default()
                .as_bytes()
                .to_vec(),
        ),
    };
    let provenance = armloop_rt::Provenance::new(&bytes, started);
    // A bad plant table starts nothing: checked before the loop thread exists.
    plant_emulator::registry::validate(&scenario, &file)?;
    let stop = armloop_rt::install_termination_flag()?;
    // A panic on any thread raises `stop`: the loop leaves through its safe stop.
    armloop_rt::install_panic_guard("plant-emulator", &stop);
    // Before the driver loop's real-time set-up: the notifier thread stays SCHED_OTHER, unpinned.
    let _notify = armloop_rt::notify::start("plant-emulator", &stop)?;
    let mut hw = plant_emulator::registry::build(&scenario)?;
    let period_ns = scenario.timing.period_ns();
    let cfg = DriverConfig {
        arm_name: scenario.arm_name.clone(),
        role: "plant-emulator".to_string(),
        period_ns,
        command_timeout_ns: scenario.plant.command_timeout_ns(),
        invalid_command_limit: INVALID_COMMAND_LIMIT,
        rt: scenario.rt.plant_request(&armloop_rt::allowed_cpus()),
        max_ticks,
    };
    let opts = DriverOptions {
        sensor_triggered: scenario.timing.trigger == scenarios::TriggerMode::Sensor,
        command_wait_ns: 0,
        hlog_dir: out.clone(),
        hlog_rotation: scenario.output.rotation(service),
        live_report: live_report(&scenario, out.as_deref(), service, &provenance),
    };
    // The plant is wrapped in the injector only when a fault is asked for, and only an
    // emulated backend takes one (finding 12).
    let served = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if plan.is_empty() {
            Ok(run_driver_with(&mut hw, &cfg, &stop, &opts)?)
        } else {
            let injector = FaultInjector::new(&mut hw, plan)?;
            plan.start_side_panic(period_ns)?;
            Ok::<_, PlantError>(run_driver_with(injector, &cfg, &stop, &opts)?)
        }
    }));
    let report = match served {
        Ok(r) => r?,
        Err(payload) => {
            // The driver core safe-stopped on unwinding; once more here (idempotent), on the
            // plant itself, so that no path out of a panic leaves torque applied.
            hw.safe_stop();
            eprintln!(
                "plant-emulator: the loop panicked ({}); the hardware was safe-stopped",
                armloop_rt::panic_message(payload.as_ref())
            );
            return Ok(());
        }
    };
    let full = PlantReport {
        source: "plant".to_string(),
        pid: std::process::id(),
        scenario: scenario.name.clone(),
        arm_name: scenario.arm_name.clone(),
        period_us: scenario.timing.period_us,
        driver: report,
        plant: Some(PlantTruth::of(hw.as_ref())),
        provenance: Some(provenance),
    };
    if let Some(dir) = out {
        let path = dir.join(REPORT);
        armloop_rt::write_json_atomic(&path, &full).map_err(|e| PlantError::Output {
            file: path.display().to_string(),
            reason: e.to_string(),
        })?;
    }
    Ok(())
}

/// The plant's report file.
const REPORT: &str = "plant-report.json";

/// Service mode: `plant-report.json` rewritten every `[output] report_interval_s` while the
/// loop runs (the driver's counters and timing; the plant's truth comes at exit).
fn live_report(
    scenario: &Scenario,
    out: Option<&std::path::Path>,
    service: bool,
    provenance: &armloop_rt::Provenance,
) -> Option<hw_driver::live_report::LiveReport> {
    let every_ns = scenario.output.report_interval_ns(service)?;
    let path = out?.join(REPORT);
    let (name, arm, period_us) = (
        scenario.name.clone(),
        scenario.arm_name.clone(),
        scenario.timing.period_us,
    );
    let provenance = provenance.clone();
    let write = move |driver: &hw_driver::DriverReport| {
        let report = PlantReport {
            source: "plant".to_string(),
            pid: std::process::id(),
            scenario: name.clone(),
            arm_name: arm.clone(),
            period_us,
            driver: driver.clone(),
            plant: None,
            provenance: Some(provenance.clone()),
        };
        if let Err(e) = armloop_rt::write_json_atomic(&path, &report) {
            eprintln!("plant-emulator: warning: {e}");
        }
    };
    Some(hw_driver::live_report::LiveReport {
        every_ns,
        write: std::sync::Arc::new(write),
    })
}

/// `dxl-bus`: exit 0 after SIGINT/SIGTERM, 2 on bad input, 4 after a panic.
fn dxl_bus(args: plant_emulator::dxl_bus::DxlBusArgs) -> ExitCode {
    match std::panic::catch_unwind(|| plant_emulator::dxl_bus::run_dxl_bus(args)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("plant-emulator dxl-bus: error: {e}");
            ExitCode::from(2)
        }
        Err(_) => ExitCode::from(EXIT_PANICKED),
    }
}

fn main() -> ExitCode {
    armloop_rt::alloc_guard::abort_on_rt_heap_allocation(
        std::env::var_os("ARMLOOP_ABORT_ON_RT_ALLOC").is_some(),
    );
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            scenario,
            out,
            max_ticks,
            service,
            inject_nan_sensor_after,
            inject_panic_after,
            inject_panic_in,
        } => run(
            RunArgs {
                scenario,
                out,
                max_ticks,
                service,
            },
            InjectionPlan {
                nan_sensor_after_reads: inject_nan_sensor_after,
                panic_after_ticks: inject_panic_after,
                panic_in: inject_panic_in,
            },
        ),
        Command::DxlBus(args) => return dxl_bus(args),
        Command::Replay {
            arm,
            torques,
            x0,
            out,
        } => (|| {
            let params = arm_model::ArmParams::load(&arm)?;
            let rows = replay::read_torques(&torques)?;
            let x0 = replay::parse_x0(&x0)?;
            let states = replay::replay(&params, &rows, x0);
            replay::write_trajectory(&out, &states)
        })(),
    };
    if armloop_rt::panicked() {
        // A panic on another thread stopped the loop through its safe stop (or the loop's
        // own panic unwound through the driver core's); the hook printed what and where.
        if let Err(e) = &result {
            eprintln!("plant-emulator: error: {e}");
        }
        eprintln!("plant-emulator: exiting after a panic; the hardware was safe-stopped");
        return ExitCode::from(EXIT_PANICKED);
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("plant-emulator: error: {e}");
            ExitCode::from(2)
        }
    }
}
