//! `armloop simulate`: a scenario offline in one process, controller and plant in lockstep on
//! a simulated clock, faster than real time. It runs the very code of the daemons: the same
//! `ControllerCycle`, the same plant (from `plant_emulator::registry`) behind the daemon's own driver tick
//! (`hw_driver::DriverCore`), rows written by the controller's telemetry writer, on the
//! daemons' nominal schedule ([`Lockstep`]). It writes the same `telemetry.csv` and
//! `summary.json` (mode "offline") as `armloop run`, and repeats bit for bit.

use crate::error::ToolError;
use crate::launcher::{resolve_scenario, RunRequest};
use crate::run_dir;
use crate::summary::{self, Summary};
use armloop_rt::{EventLog, HostFacts, RtReport};
use controller::report::{IpcSummary, RtSummary, SafetySummary};
use controller::telemetry::{write_row, CSV_HEADER};
use controller::timing::ControllerTiming;
use controller::tracking::TrackingStats;
use controller::{ControllerCycle, ControllerReport};
use ipc_types::TelemetryFrame;
use scenarios::Scenario;
use std::collections::BTreeMap;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

mod lockstep;
pub use lockstep::{ControllerPort, Lockstep, LockstepCycle};

/// What `armloop simulate` was asked to do.
#[derive(Debug, Clone, Default)]
pub struct SimulateRequest {
    pub scenario: Option<PathBuf>,
    pub duration_s: Option<f64>,
    pub out: Option<PathBuf>,
}

/// What an offline run produced.
#[derive(Debug)]
pub struct SimOutcome {
    pub dir: PathBuf,
    pub summary: Summary,
}

fn file_err(path: &Path, e: impl std::fmt::Display) -> ToolError {
    ToolError::File {
        file: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Loads the scenario (or the default), runs it offline and writes the run folder.
pub fn simulate(req: &SimulateRequest) -> Result<SimOutcome, ToolError> {
    let (scenario, file) = resolve_scenario(&RunRequest {
        scenario: req.scenario.clone(),
        duration_s: req.duration_s,
        out: req.out.clone(),
    })?;
    let dir = run_dir::create(req.out.as_deref())?;
    run_dir::write(&dir, "scenario.toml", &scenario.to_toml_string()?)?;
    let summary = simulate_into(&scenario, &file, &dir)?;
    Ok(SimOutcome { dir, summary })
}

/// `armloop simulate`: runs, prints the summary, and returns the exit code.
pub fn command(req: &SimulateRequest) -> std::process::ExitCode {
    match simulate(req) {
        Ok(o) => {
            print!(
                "{}",
                summary::render(&o.summary, &o.dir.display().to_string())
            );
            if let Some(f) = &o.summary.safety.fault {
                eprintln!("armloop: the run ended on a latched fault: {f}");
                return std::process::ExitCode::from(1);
            }
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("armloop: error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

/// Runs `scenario` offline, writing `telemetry.csv` and `summary.json` into `dir`.
pub fn simulate_into(scenario: &Scenario, file: &str, dir: &Path) -> Result<Summary, ToolError> {
    let csv_path = dir.join("telemetry.csv");
    let f = std::fs::File::create(&csv_path).map_err(|e| file_err(&csv_path, e))?;
    let mut w = BufWriter::with_capacity(1 << 20, f);
    writeln!(w, "{CSV_HEADER}").map_err(|e| file_err(&csv_path, e))?;
    let report =
        run_lockstep(scenario, file, |frame| write_row(&mut w, frame)).map_err(|e| match e {
            LockstepError::Tool(t) => t,
            LockstepError::Io(io) => file_err(&csv_path, io),
        })?;
    w.flush().map_err(|e| file_err(&csv_path, e))?;
    let summary = summary::build(&report, None, "offline", BTreeMap::new());
    let text = serde_json::to_string_pretty(&summary)
        .map_err(|e| file_err(&dir.join("summary.json"), e))?;
    run_dir::write(dir, "summary.json", &text)?;
    Ok(summary)
}

/// Why the lockstep loop stopped early.
#[derive(Debug)]
pub enum LockstepError {
    Tool(ToolError),
    Io(std::io::Error),
}

impl From<ToolError> for LockstepError {
    fn from(e: ToolError) -> Self {
        Self::Tool(e)
    }
}

/// The lockstep loop: every controller cycle's telemetry frame goes to `sink` (in order).
pub fn run_lockstep(
    scenario: &Scenario,
    file: &str,
    mut sink: impl FnMut(&TelemetryFrame) -> std::io::Result<()>,
) -> Result<ControllerReport, LockstepError> {
    plant_emulator::registry::validate(scenario, file).map_err(ToolError::from)?;
    let mut cycle: ControllerCycle =
        controller::runtime::check_scenario(scenario, file).map_err(ToolError::from)?;
    let period_ns = scenario.timing.period_ns();
    let duration_s = controller::runtime::run_duration_s(scenario, &cycle);
    let total_cycles = (duration_s * 1e9 / period_ns as f64).round() as u64;
    let mut events = EventLog::with_capacity(4096);
    let mut stats = TrackingStats::default();
    let timing = ControllerTiming::new(scenario.timing.deadline_budget_ns())
        .map_err(|e| ToolError::from(controller::ControllerError::from(e)))?;

    let plant = plant_emulator::registry::build(scenario)
        .map_err(|e| ToolError::RunFailed(format!("plant: {e}")))?;
    let mut lockstep = Lockstep::new(plant, scenario, &mut cycle, &mut events)?;
    let mut rows = 0u64;
    let mut end_reason = "completed";
    for k in 0..total_cycles {
        let LockstepCycle {
            out,
            t_s,
            release_ns,
        } = lockstep.step(k)?;
        let mut tf = out.telemetry(t_s, k, release_ns);
        tf.header.sequence = lockstep.port.command_sequence;
        tf.header.publish_time_ns = release_ns;
        tf.sensor_to_command_ns = release_ns.saturating_sub(out.sensor_sample_ns);
        stats.add_frame(&tf);
        sink(&tf).map_err(LockstepError::Io)?;
        rows += 1;
        if lockstep.port.cycle().fault().is_some() {
            end_reason = "fault";
            break;
        }
    }
    let command_sequence = lockstep.port.command_sequence;
    let command_frames_lost = lockstep.core.guard().frames_lost;
    let mut plant_side = lockstep.core.events().records();
    let plant_events_dropped = lockstep.core.events().dropped();
    drop(lockstep);

    let wd = cycle.watchdog();
    let mut all_events = events.records();
    all_events.append(&mut plant_side);
    all_events.sort_by_key(|e| e.t_ns);
    Ok(ControllerReport {
        source: "simulate".to_string(),
        pid: std::process::id(),
        scenario: scenario.name.clone(),
        law: cycle.law_name().to_string(),
        velocity_estimator: cycle.estimator_name(),
        period_us: scenario.timing.period_us,
        cycles: rows,
        duration_s,
        end_reason: end_reason.to_string(),
        tracking: stats.summary(),
        timing: timing.summary(0),
        ipc: IpcSummary {
            sensor_frames: rows,
            command_frames: command_sequence,
            sensor_frames_lost: wd.frames_lost,
            command_frames_lost,
            invalid_frames: wd.invalid_frames,
            held_cycles: wd.held_cycles,
            old_samples: wd.old_samples,
            telemetry_rows: rows,
            telemetry_dropped: 0,
        },
        rt: RtSummary {
            obtained: RtReport {
                policy: "offline".to_string(),
                priority: 0,
                cpu: None,
                memory_locked: false,
                cpu_dma_latency_held: false,
                housekeeping_cpus: Vec::new(),
                kernel_preempt: armloop_rt::kernel_preempt_model(),
                degraded: vec!["offline lockstep run on a simulated clock: no real-time set-up, no timing measured".to_string()],
            },
            allocations_in_loop: 0,
            pool_allocations_in_loop: 0,
            pool_high_water: 0,
            // Nothing timed offline (a measured share would break bit-for-bit repeats), and
            // no wake-up: the simulated clock jumps to each release.
            loop_cpu_share: 0.0,
            wake: String::new(),
            host: HostFacts::read(),
        },
        safety: SafetySummary {
            events: all_events,
            events_dropped: events.dropped() + plant_events_dropped,
            events_forgotten: 0,
            fault: cycle.fault().map(str::to_string),
            sensor_stale_cycles: controller::cycle::watchdog_config(&scenario.safety, period_ns)
                .sensor_stale_cycles,
        },
        provenance: None,
    })
}
