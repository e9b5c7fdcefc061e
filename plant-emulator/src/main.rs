//! `plant-emulator`: the emulated arm served on the arm's channels (`run`), or the offline
//! model check (`replay`).

use armloop_rt::alloc_guard::CountingAllocator;
use clap::{Parser, Subcommand};
use hw_driver::{run_driver_with, DriverConfig, DriverOptions, INVALID_COMMAND_LIMIT};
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
        /// Fault injection: after this many ticks the encoders report NaN.
        #[arg(long, hide = true)]
        inject_nan_sensor_after: Option<u64>,
    },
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

fn run(
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
    max_ticks: Option<u64>,
    inject_nan_sensor_after: Option<u64>,
) -> Result<(), PlantError> {
    let (scenario, file) = match scenario {
        Some(p) => (Scenario::load(&p)?, p.display().to_string()),
        None => (
            Scenario::builtin(scenarios::DEFAULT_SCENARIO)?,
            format!("builtin:{}", scenarios::DEFAULT_SCENARIO),
        ),
    };
    // A bad plant table starts nothing: checked before the loop thread exists.
    plant_emulator::registry::validate(&scenario, &file)?;
    let stop = armloop_rt::install_termination_flag()?;
    let mut hw = plant_emulator::registry::build(&scenario)?;
    let period_ns = scenario.timing.period_ns();
    let cfg = DriverConfig {
        arm_name: scenario.arm_name.clone(),
        role: "plant-emulator".to_string(),
        period_ns,
        command_timeout_ns: scenario.plant.command_timeout_ns(period_ns),
        invalid_command_limit: INVALID_COMMAND_LIMIT,
        rt: scenario.rt.plant.clone(),
        max_ticks,
    };
    let opts = DriverOptions {
        sensor_triggered: scenario.timing.trigger == scenarios::TriggerMode::Sensor,
        command_wait_ns: 0,
        hlog_dir: out.clone(),
    };
    let report = run_driver_with(
        plant_emulator::fault_injection::FaultInjector::new(&mut hw, inject_nan_sensor_after),
        &cfg,
        &stop,
        &opts,
    )?;
    let full = PlantReport {
        source: "plant".to_string(),
        pid: std::process::id(),
        scenario: scenario.name.clone(),
        arm_name: scenario.arm_name.clone(),
        period_us: scenario.timing.period_us,
        driver: report,
        plant: PlantTruth::of(hw.as_ref()),
    };
    if let Some(dir) = out {
        let path = dir.join("plant-report.json");
        let text = serde_json::to_string_pretty(&full).map_err(|e| PlantError::Output {
            file: path.display().to_string(),
            reason: e.to_string(),
        })?;
        std::fs::write(&path, text).map_err(|e| PlantError::Output {
            file: path.display().to_string(),
            reason: e.to_string(),
        })?;
    }
    Ok(())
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
            inject_nan_sensor_after,
        } => run(scenario, out, max_ticks, inject_nan_sensor_after),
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
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("plant-emulator: error: {e}");
            ExitCode::from(2)
        }
    }
}
