//! The `hw-driver` process (`hw-driver run`): loads the scenario, builds the backend its
//! `[hardware]` table names (Dynamixel servos on a serial bus, or the replay of a recorded
//! run folder), serves `hil/<arm>/sensor` and `hil/<arm>/command` through the one
//! driver loop ([`crate::run_driver_with`]: the plant emulator's tick, watchdog and report),
//! and writes `hw-driver-report.json` and `bus_round_trip.hlog` into `--out`.
//!
//! Exit codes, as the plant emulator's: 0 ended by a signal or `--max-ticks`; 2 bad input or
//! nothing could start (scenario, port, a servo missing at start); 3 a fault stopped the arm
//! (safe-stopped; the reason is in the report and on stderr, one line); 4 panicked.

mod monitor;
pub mod round_trip_log;

use crate::daemon_report::{BusReport, HwDriverReport};
use crate::dynamixel::backend::{BackendConfig, DxlConfigError, DynamixelBackend};
use crate::dynamixel::serial::{SerialError, SerialPort};
use crate::{run_driver_with, DriverConfig, DriverError, DriverOptions, INVALID_COMMAND_LIMIT};
use scenarios::{HardwareBackend, Scenario};
use std::path::{Path, PathBuf};

/// Exit code: ended by a signal or `--max-ticks`.
pub const EXIT_OK: u8 = 0;
/// Exit code: bad input, or nothing could start.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code: a fault safe-stopped the arm.
pub const EXIT_FAULT: u8 = 3;
/// Exit code: the loop panicked (the hardware was safe-stopped).
pub const EXIT_PANICKED: u8 = 4;

/// What `hw-driver run` was asked.
#[derive(Debug, Clone)]
pub struct RunArgs {
    pub scenario: PathBuf,
    pub out: Option<PathBuf>,
    /// Overrides `[hardware] port`.
    pub port: Option<String>,
    pub read_only: bool,
    pub max_ticks: Option<u64>,
    /// Service mode (`armloop up`): the `.hlog` files rotate and the report is rewritten
    /// periodically (the scenario's `[output]`).
    pub service: bool,
}

/// Why `hw-driver` could not run (each one line).
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    #[error(transparent)]
    Scenario(#[from] scenarios::ScenarioError),
    #[error("{file}: [hardware] backend = \"emulator\" (or no [hardware] table): hw-driver drives real hardware; serve this scenario with `plant-emulator run`")]
    NotHardware { file: String },
    #[error("{file}: {source}")]
    Config {
        file: String,
        source: DxlConfigError,
    },
    #[error(transparent)]
    Serial(#[from] SerialError),
    #[error("{file}: [hardware] backend = \"replay\": {reason}")]
    Replay { file: String, reason: String },
    #[error(transparent)]
    Rt(#[from] armloop_rt::RtError),
    #[error(transparent)]
    Driver(#[from] DriverError),
    #[error("cannot write {file}: {reason}")]
    Output { file: String, reason: String },
}

/// Runs `hw-driver run`; returns the exit code. Errors and the fault are printed on stderr.
pub fn run(args: &RunArgs) -> u8 {
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| serve(args)));
    let code = match result {
        Ok(Ok(code)) => code,
        Ok(Err(e)) => {
            eprintln!("hw-driver: error: {e}");
            EXIT_BAD_INPUT
        }
        Err(payload) => {
            eprintln!(
                "hw-driver: the loop panicked ({}); the hardware was safe-stopped",
                armloop_rt::panic_message(payload.as_ref())
            );
            EXIT_PANICKED
        }
    };
    if armloop_rt::panicked() {
        eprintln!("hw-driver: exiting after a panic; the hardware was safe-stopped");
        return EXIT_PANICKED;
    }
    code
}

fn serve(args: &RunArgs) -> Result<u8, DaemonError> {
    started();
    let file = args.scenario.display().to_string();
    let scenario = Scenario::load(&args.scenario)?;
    let period_ns = scenario.timing.period_ns();
    match scenario.hardware() {
        HardwareBackend::Emulator => Err(DaemonError::NotHardware { file }),
        HardwareBackend::Replay(r) => {
            let backend =
                crate::replay::ReplayBackend::open_dir(&r.run, period_ns).map_err(|e| {
                    DaemonError::Replay {
                        file,
                        reason: e.to_string(),
                    }
                })?;
            serve_replay(args, &scenario, backend)
        }
        HardwareBackend::Dynamixel(hw) => {
            let cfg = BackendConfig::resolve(hw, args.port.as_deref(), period_ns, args.read_only)
                .map_err(|source| DaemonError::Config {
                file: file.clone(),
                source,
            })?;
            serve_dynamixel(args, &scenario, cfg)
        }
    }
}

fn driver_config(scenario: &Scenario, role: &str, max_ticks: Option<u64>) -> DriverConfig {
    DriverConfig {
        arm_name: scenario.arm_name.clone(),
        role: role.to_string(),
        period_ns: scenario.timing.period_ns(),
        command_timeout_ns: scenario.plant.command_timeout_ns(),
        invalid_command_limit: INVALID_COMMAND_LIMIT,
        rt: scenario.rt.plant_request(&armloop_rt::allowed_cpus()),
        max_ticks,
    }
}

fn serve_dynamixel(
    args: &RunArgs,
    scenario: &Scenario,
    cfg: BackendConfig,
) -> Result<u8, DaemonError> {
    // The port first, for an error that names it (the backend opens it again at configure).
    drop(SerialPort::open(&cfg.port, cfg.baud)?);
    let latency_timer = lower_latency(&cfg.port);
    let stop = armloop_rt::install_termination_flag()?;
    armloop_rt::install_panic_guard("hw-driver", &stop);
    // Before the driver loop's real-time set-up: the notifier thread stays SCHED_OTHER, unpinned.
    let _notify = armloop_rt::notify::start("hw-driver", &stop)?;
    let mut backend = DynamixelBackend::new(cfg)?;
    let rt_log = match args.out.as_deref() {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| DaemonError::Output {
                file: dir.display().to_string(),
                reason: e.to_string(),
            })?;
            let (ring, log) = round_trip_log::start(
                dir,
                format!("hw-driver bus round trip of arm {}", scenario.arm_name),
                scenario.output.rotation(args.service),
            )?;
            backend.record_round_trips(ring);
            Some(log)
        }
        None => None,
    };
    let _monitor = if args.read_only {
        let (ring, m) = monitor::start().map_err(|e| DaemonError::Output {
            file: "stdout (read-only monitor)".to_string(),
            reason: e.to_string(),
        })?;
        backend.monitor(ring);
        Some(m)
    } else {
        None
    };
    let dcfg = driver_config(scenario, "hw-driver-dynamixel", args.max_ticks);
    let opts = driver_options(args, scenario, "dynamixel");
    let served = run_driver_with(&mut backend, &dcfg, &stop, &opts);
    let start_fault = backend.fault().map(|f| f.to_string());
    let ended = ended(served, start_fault, "every servo's torque is off")?;
    if let Some(log) = rt_log {
        if let Err(e) = log.finish() {
            eprintln!("hw-driver: warning: {e}");
        }
    }
    let fault = backend.fault().map(|f| f.to_string());
    let bus = BusReport::of(&backend, latency_timer);
    finish(args, scenario, "dynamixel", ended, fault, Some(bus))
}

/// The loop's options: the trigger, the `.hlog` folder and rotation, and in service mode the
/// periodic `hw-driver-report.json` (the driver's counters and timing while it runs; the bus's
/// own report and the events come at exit).
fn driver_options(args: &RunArgs, scenario: &Scenario, backend: &str) -> DriverOptions {
    let every_ns = scenario.output.report_interval_ns(args.service);
    let live = match (args.out.as_ref(), every_ns) {
        (Some(dir), Some(every_ns)) => {
            let (dir, backend) = (dir.clone(), backend.to_string());
            let (name, arm, period_us) = (
                scenario.name.clone(),
                scenario.arm_name.clone(),
                scenario.timing.period_us,
            );
            let provenance = provenance(args);
            let write = move |driver: &crate::DriverReport| {
                let report = HwDriverReport {
                    source: "hw-driver".to_string(),
                    pid: std::process::id(),
                    scenario: name.clone(),
                    arm_name: arm.clone(),
                    period_us,
                    backend: backend.clone(),
                    driver: driver.clone(),
                    bus: None,
                    fault: None,
                    provenance: Some(provenance.clone()),
                };
                let path = dir.join("hw-driver-report.json");
                if let Err(e) = armloop_rt::write_json_atomic(&path, &report) {
                    eprintln!("hw-driver: warning: {e}");
                }
            };
            Some(crate::live_report::LiveReport {
                every_ns,
                write: std::sync::Arc::new(write),
            })
        }
        _ => None,
    };
    DriverOptions {
        sensor_triggered: scenario.timing.trigger == scenarios::TriggerMode::Sensor,
        command_wait_ns: 0,
        hlog_dir: args.out.clone(),
        hlog_rotation: scenario.output.rotation(args.service),
        live_report: live,
    }
}

/// This process's provenance: the scenario file's bytes as read now, the start time.
fn provenance(args: &RunArgs) -> armloop_rt::Provenance {
    let bytes = std::fs::read(&args.scenario).unwrap_or_default();
    armloop_rt::Provenance::new(&bytes, started())
}

/// When this process started (the first call's time; `serve` calls it first).
fn started() -> std::time::SystemTime {
    static STARTED: std::sync::OnceLock<std::time::SystemTime> = std::sync::OnceLock::new();
    *STARTED.get_or_init(std::time::SystemTime::now)
}

/// How the loop ended: its report (None if nothing started) and the exit code.
fn ended(
    served: Result<crate::DriverReport, DriverError>,
    start_fault: Option<String>,
    safe: &str,
) -> Result<(Option<crate::DriverReport>, u8), DaemonError> {
    match served {
        Ok(report) => Ok((Some(report), EXIT_OK)),
        Err(DriverError::HardwareFault { report, .. }) => Ok((Some(*report), EXIT_FAULT)),
        // Configure or activate failed: nothing started (the core safe-stopped the hardware).
        Err(DriverError::Hardware(e)) => {
            let why = start_fault.unwrap_or_else(|| e.to_string());
            eprintln!("hw-driver: error: {why}; nothing was started, {safe}");
            Ok((None, EXIT_BAD_INPUT))
        }
        Err(e) => Err(e.into()),
    }
}

/// Prints the fault line, writes the report, returns the exit code.
fn finish(
    args: &RunArgs,
    scenario: &Scenario,
    backend: &str,
    (driver, code): (Option<crate::DriverReport>, u8),
    fault: Option<String>,
    bus: Option<BusReport>,
) -> Result<u8, DaemonError> {
    // A fault the backend did not describe (the replay's end) is the core's hardware event.
    let fault = fault.or_else(|| {
        (code == EXIT_FAULT).then(|| {
            driver
                .as_ref()
                .and_then(|d| d.events.iter().rev().find(|e| e.kind == "hardware_fault"))
                .map_or_else(|| "the hardware failed".to_string(), |e| e.reason.clone())
        })
    });
    if code == EXIT_FAULT {
        eprintln!(
            "hw-driver: fault: {}; the arm was safe-stopped (torque off)",
            fault.as_deref().unwrap_or("the hardware failed")
        );
    }
    if let (Some(dir), Some(driver)) = (args.out.as_deref(), driver) {
        let report = HwDriverReport {
            source: "hw-driver".to_string(),
            pid: std::process::id(),
            scenario: scenario.name.clone(),
            arm_name: scenario.arm_name.clone(),
            period_us: scenario.timing.period_us,
            backend: backend.to_string(),
            driver,
            bus,
            fault,
            provenance: Some(provenance(args)),
        };
        write_report(dir, &report)?;
    }
    Ok(code)
}

/// The replay backend: the recorded frames at the recorded rate; nothing is applied.
fn serve_replay(
    args: &RunArgs,
    scenario: &Scenario,
    mut backend: crate::replay::ReplayBackend,
) -> Result<u8, DaemonError> {
    if let Some(dir) = args.out.as_deref() {
        std::fs::create_dir_all(dir).map_err(|e| DaemonError::Output {
            file: dir.display().to_string(),
            reason: e.to_string(),
        })?;
    }
    let stop = armloop_rt::install_termination_flag()?;
    armloop_rt::install_panic_guard("hw-driver", &stop);
    // Before the driver loop's real-time set-up: the notifier thread stays SCHED_OTHER, unpinned.
    let _notify = armloop_rt::notify::start("hw-driver", &stop)?;
    let dcfg = driver_config(scenario, "hw-driver-replay", args.max_ticks);
    let opts = driver_options(args, scenario, "replay");
    let served = run_driver_with(&mut backend, &dcfg, &stop, &opts);
    let ended = ended(served, None, "nothing is applied by a replay")?;
    finish(args, scenario, "replay", ended, None, None)
}

/// Lowers the USB adapter's latency timer to 1 ms where it can (16 ms by default on FTDI
/// adapters: far more than a 1 ms cycle): sysfs, else ASYNC_LOW_LATENCY; warns, never fails,
/// when it cannot. Which one was used (or why neither) goes into the report.
fn lower_latency(port: &str) -> Option<String> {
    use crate::dynamixel::latency::lower_latency_timer;
    let text = match lower_latency_timer(Path::new(port)) {
        Ok(outcome) => {
            let t = outcome.to_string();
            if outcome.is_warning() {
                eprintln!("hw-driver: warning: {t}");
            }
            t
        }
        Err(e) => {
            let t = format!("latency timer not checked: {e}");
            eprintln!("hw-driver: warning: {t}");
            t
        }
    };
    Some(text)
}

fn write_report(dir: &Path, report: &HwDriverReport) -> Result<(), DaemonError> {
    let path = dir.join("hw-driver-report.json");
    let out = |e: String| DaemonError::Output {
        file: path.display().to_string(),
        reason: e,
    };
    armloop_rt::write_json_atomic(&path, report).map_err(|e| out(e.to_string()))
}
