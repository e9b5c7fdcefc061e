//! `armloop bench`: in one run and under the same settings, (a) the wake-up latency of a bare
//! `clock_nanosleep` loop, (e) cyclictest when installed, (b) a raw iceoryx2 ping-pong between
//! two processes, (c) the armloop controller and emulator in timer and in sensor-triggered mode,
//! and (d) one step of every law; prints each figure (medians over `--runs`) and the ratios
//! armloop / floor against the targets, and writes `bench.json`.

use crate::bench_loops::{self, BareRun, StepTiming};
use crate::cyclictest::{self, CyclictestRun};
use crate::error::ToolError;
use crate::launcher::{self, RunRequest};
use crate::pingpong::{self, PingPongRun};
use crate::run_dir;
use crate::summary::Quantiles;
use armloop_rt::{HostFacts, Percentiles, RtRequest, TerminationFlag};
use scenarios::{Scenario, TriggerMode};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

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
    pub wakeup_us: Quantiles,
    pub execution_us: Quantiles,
    pub sensor_to_command_us: Quantiles,
    pub round_trip_us: Quantiles,
    pub plant_tick_latency_us: Option<Quantiles>,
    pub deadline_misses: u64,
    pub skipped_releases: u64,
    pub allocations_in_loop: u64,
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
    /// Sensor trigger, controller and plant on their own CPUs (the scenario's placement).
    pub sensor: ArmloopRun,
    /// Sensor trigger, the plant pinned to the controller's CPU.
    pub sensor_one_core: ArmloopRun,
    pub steps: Vec<StepTiming>,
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
    /// Each run's value.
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
    pub cyclictest: Option<String>,
    pub medians: Vec<Row>,
    pub ratios: Vec<Ratio>,
    pub each_run: Vec<BenchRun>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn q_of(p: &Percentiles) -> Quantiles {
    Quantiles::from(*p)
}

fn rows_of(run: &BenchRun) -> Vec<(String, String, Quantiles)> {
    let mut rows = vec![(
        "bare".to_string(),
        "(a) bare loop wake-up".to_string(),
        q_of(&run.bare.wakeup_us),
    )];
    if let Some(c) = &run.cyclictest {
        rows.push((
            "cyclictest".to_string(),
            "(e) cyclictest wake-up".to_string(),
            q_of(&c.wakeup_us),
        ));
    }
    rows.push((
        "pingpong".to_string(),
        "(b) iceoryx2 ping-pong, 2 cores".to_string(),
        q_of(&run.pingpong.round_trip_us),
    ));
    rows.push((
        "pingpong_one_core".to_string(),
        "(b) iceoryx2 ping-pong, 1 core".to_string(),
        q_of(&run.pingpong_one_core.round_trip_us),
    ));
    for (tag, r) in [
        ("timer", &run.timer),
        ("sensor", &run.sensor),
        ("sensor 1 core", &run.sensor_one_core),
    ] {
        let name = format!("(c) {tag}");
        rows.push((
            format!("{tag}.wakeup"),
            format!("{name}: wake-up"),
            r.wakeup_us,
        ));
        rows.push((
            format!("{tag}.execution"),
            format!("{name}: execution"),
            r.execution_us,
        ));
        rows.push((
            format!("{tag}.sensor_to_command"),
            format!("{name}: sensor→command"),
            r.sensor_to_command_us,
        ));
        rows.push((
            format!("{tag}.round_trip"),
            format!("{name}: round trip"),
            r.round_trip_us,
        ));
        if let Some(p) = r.plant_tick_latency_us {
            rows.push((
                format!("{tag}.plant_tick"),
                format!("{name}: plant tick"),
                p,
            ));
        }
    }
    for s in &run.steps {
        rows.push((
            format!("step.{}", s.what),
            format!("(d) {}", s.what),
            q_of(&s.step_us),
        ));
    }
    rows
}

/// Medians of every figure over the runs (a figure missing from a run is left out of its median).
pub fn median_rows(runs: &[BenchRun]) -> Vec<Row> {
    let all: Vec<Vec<(String, String, Quantiles)>> = runs.iter().map(rows_of).collect();
    let Some(first) = all.first() else {
        return Vec::new();
    };
    first
        .iter()
        .map(|(key, label, _)| {
            let same: Vec<Quantiles> = all
                .iter()
                .filter_map(|rs| rs.iter().find(|(k, _, _)| k == key).map(|r| r.2))
                .collect();
            let m = |f: fn(&Quantiles) -> f64| median(same.iter().map(f).collect());
            Row {
                key: key.clone(),
                label: label.clone(),
                p50: m(|q| q.p50),
                p90: m(|q| q.p90),
                p99: m(|q| q.p99),
                p999: m(|q| q.p999),
                max: m(|q| q.max),
                count: median(same.iter().map(|q| q.count as f64).collect()) as u64,
            }
        })
        .collect()
}

fn ratio(
    label: &str,
    per_run: Vec<f64>,
    unit: &'static str,
    target: &str,
    ok: impl Fn(f64) -> bool,
) -> Ratio {
    let m = median(per_run.clone());
    Ratio {
        label: label.to_string(),
        median: m,
        per_run,
        unit,
        target: target.to_string(),
        met: ok(m),
    }
}

/// The ratios and targets, per run and as medians.
pub fn ratios(runs: &[BenchRun]) -> Vec<Ratio> {
    let per =
        |f: &dyn Fn(&BenchRun) -> Option<f64>| -> Vec<f64> { runs.iter().filter_map(f).collect() };
    let mut out = vec![ratio(
        "timer wake-up p99 / bare-loop p99",
        per(&|r| Some(r.timer.wakeup_us.p99 / r.bare.wakeup_us.p99)),
        "×",
        "≤ 1.2",
        |v| v <= 1.2,
    )];
    if runs.iter().all(|r| r.cyclictest.is_some()) && !runs.is_empty() {
        out.push(ratio(
            "timer wake-up p99 / cyclictest p99",
            per(&|r| {
                r.cyclictest
                    .as_ref()
                    .map(|c| r.timer.wakeup_us.p99 / c.wakeup_us.p99)
            }),
            "×",
            "≤ 1.2",
            |v| v <= 1.2,
        ));
    }
    out.push(ratio(
        "timer deadline-miss rate",
        per(&|r| Some(100.0 * r.timer.deadline_misses as f64 / r.timer.cycles.max(1) as f64)),
        "%",
        "< 0.5 %",
        |v| v < 0.5,
    ));
    for (tag, one) in [("2 cores", false), ("1 core", true)] {
        let pick = move |r: &BenchRun| {
            if one {
                (
                    r.sensor_one_core.round_trip_us,
                    r.pingpong_one_core.round_trip_us,
                )
            } else {
                (r.sensor.round_trip_us, r.pingpong.round_trip_us)
            }
        };
        out.push(ratio(
            &format!("sensor round trip p50 / ping-pong p50, {tag}"),
            per(&|r| {
                let (a, b) = pick(r);
                Some(a.p50 / b.p50)
            }),
            "×",
            "≤ 2",
            |v| v <= 2.0,
        ));
        out.push(ratio(
            &format!("sensor round trip p99, {tag}"),
            per(&|r| Some(pick(r).0.p99)),
            "µs",
            "< 50 µs",
            |v| v < 50.0,
        ));
    }
    out.push(ratio(
        "timer execution p99 (IPC included)",
        per(&|r| Some(r.timer.execution_us.p99)),
        "µs",
        "< 20 µs",
        |v| v < 20.0,
    ));
    out.push(ratio(
        "sensor execution p99 (IPC included), 2 cores",
        per(&|r| Some(r.sensor.execution_us.p99)),
        "µs",
        "< 20 µs",
        |v| v < 20.0,
    ));
    out.push(ratio(
        "sensor execution p99 (IPC included), 1 core",
        per(&|r| Some(r.sensor_one_core.execution_us.p99)),
        "µs",
        "< 20 µs",
        |v| v < 20.0,
    ));
    if let Some(first) = runs.first() {
        for s in first.steps.iter().filter(|s| s.what.starts_with("law ")) {
            out.push(ratio(
                &format!("{} step p99", s.what),
                per(&|r| {
                    r.steps
                        .iter()
                        .find(|x| x.what == s.what)
                        .map(|x| x.step_us.p99)
                }),
                "µs",
                "< 2 µs",
                |v| v < 2.0,
            ));
        }
    }
    out
}

/// The bench's scenario: the default one on its own arm name, at the bench's period,
/// duration, priority and trigger.
pub fn bench_scenario(
    req: &BenchRequest,
    arm_name: &str,
    trigger: TriggerMode,
    one_core: bool,
) -> Result<Scenario, ToolError> {
    let mut s = Scenario::builtin(scenarios::DEFAULT_SCENARIO)?;
    s.name = format!("bench-{}", trigger.as_str());
    s.description = format!(
        "armloop bench: the default scenario at {} µs, {} trigger",
        req.period_us,
        trigger.as_str()
    );
    s.arm_name = arm_name.to_string();
    s.timing.period_us = req.period_us;
    s.timing.duration_s = Some(req.duration_s as f64);
    s.timing.deadline_budget_us = None;
    s.timing.trigger = trigger;
    // The controller one above the plant in every mode. Giving the plant (the initiator in
    // sensor mode) the higher priority, as the raw ping-pong's ping has, was measured at commit
    // a238594 (`armloop bench --runs 3`): the one-core round trip p99 stayed where it was (67.6
    // µs, 64.9 before) and the controller's execution p99 grew from 11.5 to 41.7 µs, because
    // the plant then preempts it after each command.
    s.rt.controller.fifo_priority = Some(req.priority);
    s.rt.plant.fifo_priority = Some(req.priority.saturating_sub(1).max(1));
    if one_core {
        s.rt.plant.cpu = s.rt.controller.cpu;
    }
    // The time-based defaults (100 ms of sensor silence, 100 ms command timeout) at every
    // rate, so that this host's hypervisor stalls do not end a measurement early.
    s.safety.sensor_stale_cycles = None;
    s.plant.command_timeout_periods = None;
    // ASSUMPTION (bench): the deadline watchdog counts but never latches, so a burst of misses
    // (a host stall at 10 kHz) is measured and reported instead of ending the run.
    s.safety.deadline.window_cycles = 4096;
    s.safety.deadline.max_in_window = 4095;
    s.safety.deadline.max_consecutive = u32::MAX;
    s.validate(&format!("bench scenario ({arm_name})"))?;
    Ok(s)
}

fn run_armloop(
    req: &BenchRequest,
    dir: &Path,
    arm: &str,
    trigger: TriggerMode,
    one_core: bool,
) -> Result<ArmloopRun, ToolError> {
    let s = bench_scenario(req, arm, trigger, one_core)?;
    std::fs::create_dir_all(dir).map_err(|e| ToolError::File {
        file: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    let text = format!(
        "# armloop bench scenario: the default scenario at {} µs, {} trigger{}, {} s, FIFO {}.\n# Sensor stale limit and command timeout: the 100 ms defaults (this host's hypervisor stalls);\n# the deadline watchdog counts misses but does not latch (the bench reports them).\n{}",
        req.period_us,
        trigger.as_str(),
        if one_core { ", plant on the controller's CPU" } else { "" },
        req.duration_s,
        req.priority,
        s.to_toml_string()?
    );
    let path = run_dir::write(dir, "bench-scenario.toml", &text)?;
    let outcome = launcher::run(&RunRequest {
        scenario: Some(path),
        duration_s: None,
        out: Some(dir.to_path_buf()),
    })?;
    let Some(sum) = outcome.summary else {
        return Err(ToolError::RunFailed(format!(
            "the {} run wrote no summary: {}",
            trigger.as_str(),
            outcome.failure.unwrap_or_default()
        )));
    };
    let t = &sum.timing;
    Ok(ArmloopRun {
        dir: outcome.dir.display().to_string(),
        trigger: t.trigger.clone(),
        cycles: sum.cycles,
        wakeup_us: t.wakeup_latency_us,
        execution_us: t.execution_us,
        sensor_to_command_us: t.sensor_to_command_us,
        round_trip_us: t.round_trip_us,
        plant_tick_latency_us: t.plant_tick_latency_us,
        deadline_misses: t.deadline_misses,
        skipped_releases: t.skipped_releases,
        allocations_in_loop: sum.rt.allocations_in_loop,
        failure: outcome.failure,
    })
}

/// Runs `f` on a fresh thread (so that its real-time set-up ends with it) and returns its value.
fn on_thread<T: Send + 'static>(
    name: &str,
    f: impl FnOnce() -> Result<T, ToolError> + Send + 'static,
) -> Result<T, ToolError> {
    std::thread::Builder::new()
        .name(name.to_string())
        .spawn(f)
        .map_err(|e| ToolError::RunFailed(format!("cannot start the {name} thread: {e}")))?
        .join()
        .unwrap_or_else(|_| Err(ToolError::RunFailed(format!("the {name} thread panicked"))))
}

fn rt_request(req: &BenchRequest, cpu: Option<usize>) -> RtRequest {
    RtRequest {
        fifo_priority: Some(req.priority),
        cpu,
        lock_memory: true,
        hold_cpu_dma_latency: true,
    }
}

fn run_pingpong(
    req: &BenchRequest,
    arm: &str,
    ctl_cpu: Option<usize>,
    plant_cpu: Option<usize>,
    stop: &TerminationFlag,
) -> Result<PingPongRun, ToolError> {
    // /proc/self/exe runs this very binary even if a rebuild replaced the file meanwhile.
    let exe = PathBuf::from("/proc/self/exe");
    let mut args = vec![
        "__pong".to_string(),
        "--arm".to_string(),
        arm.to_string(),
        "--priority".to_string(),
        req.priority.saturating_sub(1).max(1).to_string(),
        "--max-s".to_string(),
        (req.duration_s + 20).to_string(),
    ];
    if let Some(c) = plant_cpu {
        args.extend(["--cpu".to_string(), c.to_string()]);
    }
    let mut child = Command::new(&exe)
        .args(&args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .map_err(|e| ToolError::Spawn {
            name: "armloop __pong".to_string(),
            reason: e.to_string(),
        })?;
    let (arm_t, stop_t) = (arm.to_string(), stop.clone());
    let (period_ns, duration_ns, rt) = (
        req.period_us * 1_000,
        req.duration_s * 1_000_000_000,
        rt_request(req, ctl_cpu),
    );
    let result = on_thread("ping", move || {
        pingpong::run_ping(&arm_t, period_ns, duration_ns, &rt, &stop_t)
    });
    // The pong side exits on the stop ping; make sure, then reap it.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(3);
    loop {
        if let Ok(Some(_)) = child.try_wait() {
            break;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    result
}

/// One whole bench run.
fn run_once(
    req: &BenchRequest,
    dir: &Path,
    k: u32,
    stop: &TerminationFlag,
) -> Result<BenchRun, ToolError> {
    let base = Scenario::builtin(scenarios::DEFAULT_SCENARIO)?;
    let (ctl_cpu, plant_cpu) = (base.rt.controller.cpu, base.rt.plant.cpu);
    let period_ns = req.period_us * 1_000;
    let duration_ns = req.duration_s * 1_000_000_000;
    let pid = std::process::id();

    eprintln!(
        "armloop bench: run {}/{}: (a) bare loop, {} s",
        k + 1,
        req.runs,
        req.duration_s
    );
    let (rt, stop_t) = (rt_request(req, ctl_cpu), stop.clone());
    let bare = on_thread("bare-loop", move || {
        bench_loops::run_bare(period_ns, duration_ns, &rt, &stop_t)
    })?;

    let cyclictest = match (req.skip_cyclictest, cyclictest::find()) {
        (false, Some(bin)) => {
            eprintln!(
                "armloop bench: run {}/{}: (e) cyclictest, {} s",
                k + 1,
                req.runs,
                req.duration_s
            );
            Some(cyclictest::run(
                &bin,
                req.period_us,
                req.priority,
                ctl_cpu,
                req.duration_s,
            )?)
        }
        _ => None,
    };

    eprintln!(
        "armloop bench: run {}/{}: (b) iceoryx2 ping-pong, {} s",
        k + 1,
        req.runs,
        req.duration_s
    );
    let pingpong = run_pingpong(
        req,
        &format!("bench-pp-{pid}-{k}"),
        ctl_cpu,
        plant_cpu,
        stop,
    )?;
    eprintln!(
        "armloop bench: run {}/{}: (b) iceoryx2 ping-pong on one core, {} s",
        k + 1,
        req.runs,
        req.duration_s
    );
    let pingpong_one_core =
        run_pingpong(req, &format!("bench-p1-{pid}-{k}"), ctl_cpu, ctl_cpu, stop)?;

    eprintln!(
        "armloop bench: run {}/{}: (c) armloop, timer trigger, {} s",
        k + 1,
        req.runs,
        req.duration_s
    );
    let timer = run_armloop(
        req,
        &dir.join(format!("run{k}-timer")),
        &format!("bench-t-{pid}-{k}"),
        TriggerMode::Timer,
        false,
    )?;
    eprintln!(
        "armloop bench: run {}/{}: (c) armloop, sensor trigger, {} s",
        k + 1,
        req.runs,
        req.duration_s
    );
    let sensor = run_armloop(
        req,
        &dir.join(format!("run{k}-sensor")),
        &format!("bench-s-{pid}-{k}"),
        TriggerMode::Sensor,
        false,
    )?;
    eprintln!(
        "armloop bench: run {}/{}: (c) armloop, sensor trigger on one core, {} s",
        k + 1,
        req.runs,
        req.duration_s
    );
    let sensor_one_core = run_armloop(
        req,
        &dir.join(format!("run{k}-sensor-1core")),
        &format!("bench-s1-{pid}-{k}"),
        TriggerMode::Sensor,
        true,
    )?;

    eprintln!(
        "armloop bench: run {}/{}: (d) {} steps of every law",
        k + 1,
        req.runs,
        req.steps
    );
    let (steps_n, rt) = (req.steps, rt_request(req, ctl_cpu));
    let (steps, _) = on_thread("law-steps", move || {
        bench_loops::time_law_steps(steps_n, &rt)
    })?;
    Ok(BenchRun {
        bare,
        cyclictest,
        pingpong,
        pingpong_one_core,
        timer,
        sensor,
        sensor_one_core,
        steps,
    })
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
        cyclictest: each
            .first()
            .and_then(|r| r.cyclictest.as_ref().map(|c| c.command.clone())),
        medians: median_rows(&each),
        ratios: ratios(&each),
        each_run: each,
    };
    let text = serde_json::to_string_pretty(&report).map_err(|e| ToolError::File {
        file: dir.join("bench.json").display().to_string(),
        reason: e.to_string(),
    })?;
    run_dir::write(&dir, "bench.json", &text)?;
    Ok((dir, report))
}

/// The printed table.
pub fn render(r: &BenchReport, dir: &Path) -> String {
    let mut out = format!(
        "armloop bench: {} µs period ({:.0} Hz), {} s per measurement, {} run(s), medians shown → {}\n",
        r.period_us,
        1e6 / r.period_us as f64,
        r.duration_s,
        r.runs,
        dir.display()
    );
    out += &format!(
        "  host: {} × {}, kernel {} ({}); obtained: {}\n",
        r.host.cpu_model, r.host.cpus, r.host.kernel_release, r.host.kernel_preempt, r.rt_obtained
    );
    match &r.cyclictest {
        Some(c) => out += &format!("  cyclictest: {c}\n"),
        None => out += "  cyclictest: not installed (`apt-get install rt-tests`) or skipped\n",
    }
    out += &format!(
        "  {:<42} {:>8} {:>8} {:>8} {:>8} {:>9} {:>9}  (µs)\n",
        "figure", "p50", "p90", "p99", "p99.9", "max", "count"
    );
    for row in &r.medians {
        out += &format!(
            "  {:<42} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>9.1} {:>9}\n",
            row.label, row.p50, row.p90, row.p99, row.p999, row.max, row.count
        );
    }
    out += "  ratios and targets (median over the runs; each run in brackets):\n";
    for x in &r.ratios {
        let runs: Vec<String> = x.per_run.iter().map(|v| format!("{v:.2}")).collect();
        out += &format!(
            "  {:<42} {:>8.2} {:<2}  target {:<8} {}  [{}]\n",
            x.label,
            x.median,
            x.unit,
            x.target,
            if x.met { "met" } else { "NOT met" },
            runs.join(", ")
        );
    }
    for (k, run) in r.each_run.iter().enumerate() {
        for a in [&run.timer, &run.sensor, &run.sensor_one_core] {
            if let Some(f) = &a.failure {
                out += &format!("  run {k} {}: FAILED: {f}\n", a.trigger);
            }
            if a.allocations_in_loop != 0 {
                out += &format!(
                    "  run {k} {}: {} heap allocations in the loop\n",
                    a.trigger, a.allocations_in_loop
                );
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_of_odd_and_even_counts() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(vec![]).is_nan());
    }

    #[test]
    fn the_bench_scenario_is_valid_at_both_ends_of_the_range() {
        for period_us in [100, 1000, 10_000] {
            let req = BenchRequest {
                period_us,
                ..BenchRequest::default()
            };
            let s = bench_scenario(&req, "bench-test", TriggerMode::Sensor, true).unwrap();
            assert_eq!(s.rt.plant.cpu, s.rt.controller.cpu);
            assert_eq!(s.timing.period_us, period_us);
            assert_eq!(s.timing.trigger, TriggerMode::Sensor);
            let stale = s.safety.sensor_stale_cycles_at(s.timing.period_ns());
            assert!(u64::from(stale) * period_us >= 100_000);
        }
    }
}
