//! `armloop bench`: in one run and under the same settings, (a) the wake-up latency of a bare
//! `clock_nanosleep` loop, (e) cyclictest when installed, (b) a raw iceoryx2 ping-pong between
//! two processes, (c) the armloop controller and emulator in timer mode (sleeping, and sleeping
//! then spinning) and in sensor-triggered mode, and (d) one step of every law; prints each
//! figure (medians over `--runs`) and the ratios armloop / floor against the targets
//! with their spread, and writes `bench.json` with the host and the load each run saw
//! (`compare` reads two). With `--arms N`, instead, N service-mode arms at once (`arms`,
//! writing `bench-arms.json`).

pub mod arms;
mod arms_collect;
mod arms_proc;
pub mod arms_report;
pub mod arms_stats;
pub mod compare;
mod figures;
pub mod load;
mod render;
mod runs;

pub use figures::{median_rows, ratios, Target};
pub use render::render;
pub use runs::bench_scenario;
use runs::run_once;

use crate::bench_loops::{BareRun, StepTiming};
use crate::cyclictest::CyclictestRun;
use crate::error::ToolError;
use crate::pingpong::PingPongRun;
use crate::run_dir;
use armloop_rt::{HostFacts, Percentiles};
use serde::Serialize;
use std::path::PathBuf;

/// What `armloop bench` was asked to do.
#[derive(Debug, Clone)]
pub struct BenchRequest {
    pub period_us: u64,
    pub duration_s: u64,
    pub priority: u8,
    pub runs: u32,
    pub out: Option<PathBuf>,
    /// Timed steps per law.
    pub steps: u64,
    pub skip_cyclictest: bool,
}

impl Default for BenchRequest {
    fn default() -> Self {
        Self {
            period_us: 1000,
            duration_s: 10,
            priority: 80,
            runs: 1,
            out: None,
            steps: 100_000,
            skip_cyclictest: false,
        }
    }
}

/// One armloop run (controller + emulator) as the bench reads it.
#[derive(Debug, Clone, Serialize)]
pub struct ArmloopRun {
    pub dir: String,
    pub trigger: String,
    pub cycles: u64,
    pub wakeup_us: Percentiles,
    pub execution_us: Percentiles,
    pub sensor_to_command_us: Percentiles,
    pub round_trip_us: Percentiles,
    pub plant_tick_latency_us: Option<Percentiles>,
    pub deadline_misses: u64,
    pub skipped_releases: u64,
    pub allocations_in_loop: u64,
    /// The controller loop thread's CPU time over its wall time (fraction of one core).
    pub loop_cpu_share: f64,
    /// "sleep" or "sleep_spin <µs> us".
    pub wake: String,
    pub failure: Option<String>,
}

/// Everything one bench run measured.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRun {
    pub bare: BareRun,
    pub cyclictest: Option<CyclictestRun>,
    /// Ping on the controller's CPU, pong on the plant's (across cores).
    pub pingpong: PingPongRun,
    /// Both ends on the controller's CPU.
    pub pingpong_one_core: PingPongRun,
    pub timer: ArmloopRun,
    /// Timer trigger, sleep-then-spin wake-up with the default margin.
    pub timer_spin: ArmloopRun,
    /// Sensor trigger, controller and plant on their own CPUs (the scenario's placement).
    pub sensor: ArmloopRun,
    /// Sensor trigger, the plant pinned to the controller's CPU.
    pub sensor_one_core: ArmloopRun,
    pub steps: Vec<StepTiming>,
    /// What else the host was doing meanwhile.
    pub load: load::LoadSeen,
}

/// One printed line of figures (µs), the median over the runs.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub key: String,
    pub label: String,
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
    pub count: u64,
}

/// One ratio or target line.
#[derive(Debug, Clone, Serialize)]
pub struct Ratio {
    pub label: String,
    /// Median over the runs.
    pub median: f64,
    /// The spread of the runs: the smallest and the largest value (NaN without runs).
    pub min: f64,
    pub max: f64,
    /// Each run's value, in run order.
    pub per_run: Vec<f64>,
    pub unit: &'static str,
    pub target: String,
    pub met: bool,
}

/// `bench.json`.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub period_us: u64,
    pub duration_s: u64,
    pub priority: u8,
    pub runs: u32,
    pub host: HostFacts,
    pub rt_obtained: String,
    /// /proc/sys/kernel/sched_rt_runtime_us during the bench (-1: throttling off): the FIFO
    /// budget per second a sleep-then-spin loop spends from.
    pub sched_rt_runtime_us: Option<i64>,
    pub cyclictest: Option<String>,
    pub medians: Vec<Row>,
    pub ratios: Vec<Ratio>,
    pub each_run: Vec<BenchRun>,
}

/// Runs the whole bench `req.runs` times and writes `bench.json`.
pub fn run(req: &BenchRequest) -> Result<(PathBuf, BenchReport), ToolError> {
    if !(100..=10_000).contains(&req.period_us) {
        return Err(ToolError::RunFailed(format!(
            "--period-us {} is outside 100..=10000 µs (10 kHz to 100 Hz)",
            req.period_us
        )));
    }
    if !(1..=99).contains(&req.priority) || req.duration_s == 0 || req.runs == 0 {
        return Err(ToolError::RunFailed(
            "--priority must be 1..=99, --duration and --runs at least 1".to_string(),
        ));
    }
    let stop = armloop_rt::install_termination_flag()?;
    let dir = match &req.out {
        Some(d) => run_dir::create(Some(d))?,
        None => run_dir::create(Some(
            &PathBuf::from("runs").join(format!("bench-{}", run_dir::utc_timestamp())),
        ))?,
    };
    let mut each = Vec::new();
    for k in 0..req.runs {
        if stop.is_raised() {
            break;
        }
        match run_once(req, &dir, k, &stop) {
            Ok(r) => each.push(r),
            // Keep what the earlier runs measured; the later ones are lost.
            Err(e) if !each.is_empty() => {
                eprintln!(
                    "armloop bench: run {} failed ({e}); reporting the {} run(s) before it",
                    k + 1,
                    each.len()
                );
                break;
            }
            Err(e) => return Err(e),
        }
    }
    let rt_obtained = each
        .first()
        .map(|r| {
            let o = &r.bare.rt;
            format!(
                "{} {} on CPU {}, memory {}, cpu_dma_latency {}",
                o.policy,
                o.priority,
                o.cpu
                    .map(|c| c.to_string())
                    .unwrap_or_else(|| "-".to_string()),
                if o.memory_locked {
                    "locked"
                } else {
                    "NOT locked"
                },
                if o.cpu_dma_latency_held {
                    "held at 0"
                } else {
                    "not held"
                }
            )
        })
        .unwrap_or_default();
    let report = BenchReport {
        period_us: req.period_us,
        duration_s: req.duration_s,
        priority: req.priority,
        runs: each.len() as u32,
        host: HostFacts::read(),
        rt_obtained,
        sched_rt_runtime_us: std::fs::read_to_string("/proc/sys/kernel/sched_rt_runtime_us")
            .ok()
            .and_then(|t| t.trim().parse().ok()),
        cyclictest: each
            .first()
            .and_then(|r| r.cyclictest.as_ref().map(|c| c.command.clone())),
        medians: median_rows(&each),
        ratios: ratios(&each, req.period_us),
        each_run: each,
    };
    let text = serde_json::to_string_pretty(&report).map_err(|e| ToolError::File {
        file: dir.join("bench.json").display().to_string(),
        reason: e.to_string(),
    })?;
    run_dir::write(&dir, "bench.json", &text)?;
    Ok((dir, report))
}
