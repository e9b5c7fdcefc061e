//! `armloop bench --arms N [--duration S] [--out DIR] [--kill-plant K --at T]`: N arms in
//! service mode on this host at once (each `armloop up` with its own name, scenario copy and
//! run folder), each looping the default trajectory for S seconds; per arm the controller's
//! wake-up percentiles, deadline misses, skipped releases, frames lost, tracking RMS, the CPU
//! share and RSS of both daemons, and the host's /dev/shm use. With `--kill-plant K --at T`,
//! arm K's plant is SIGKILLed T s into the window and every arm's figures before and after
//! are reported side by side: the fault isolation check in one command.

use super::arms_collect::{Collected, Collector};
use super::arms_proc::{cpu_ticks, monotonic_ns, rss_kib, shm_used_bytes, ticks_per_s};
use super::arms_report::{ArmFigures, ArmsReport, Kill};
use super::arms_stats::{cpu_pct, frames_lost_between, status_at, window, WindowFigures};
use super::{bench_scenario, BenchRequest};
use crate::error::ToolError;
use crate::run_dir;
use crate::service::{ctl, down, up};
use armloop_rt::HostFacts;
use scenarios::{Scenario, TriggerMode, WakeMode};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// ASSUMPTION: at most 8 arms, the subscriber limit of `hil/<arm>/status` and `/telemetry`
/// is per arm, but this 2-vCPU host gains nothing from more than a few.
pub const MAX_ARMS: usize = 8;

/// How long every arm may take to reach `running` after its first `start`.
const RUNNING_TIMEOUT: Duration = Duration::from_secs(30);

/// How often the bench looks at the arms (re-starts a finished trajectory, kills on time).
const TICK: Duration = Duration::from_millis(50);

/// A `holding` older than this after a `start` is the state before it (status frames come at
/// 5 Hz): longer than two of their periods.
const STALE_STATE_NS: u64 = 500_000_000;

/// What `armloop bench --arms` was asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmsRequest {
    pub arms: usize,
    pub duration_s: f64,
    pub period_us: u64,
    pub priority: u8,
    pub out: Option<PathBuf>,
    /// (arm index, seconds into the window).
    pub kill_plant: Option<(usize, f64)>,
}

/// The name of arm `k` of the bench.
pub fn arm_name(k: usize) -> String {
    format!("bench{k}")
}

/// Checks the request; one line naming what is wrong.
pub fn check(req: &ArmsRequest) -> Result<(), ToolError> {
    let bad = |flag: &'static str, reason: String| Err(ToolError::BadFlag { flag, reason });
    if !(1..=MAX_ARMS).contains(&req.arms) {
        return bad("--arms", format!("{} is outside 1..={MAX_ARMS}", req.arms));
    }
    if !(req.duration_s > 0.0 && req.duration_s <= 3600.0) {
        return bad(
            "--duration",
            format!("{} s is outside (0, 3600] s", req.duration_s),
        );
    }
    if let Some((k, at)) = req.kill_plant {
        if k >= req.arms {
            return bad(
                "--kill-plant",
                format!("arm {k} does not exist (arms 0..{})", req.arms),
            );
        }
        if !(at > 0.0 && at < req.duration_s) {
            return bad(
                "--at",
                format!("{at} s is not inside the {} s window", req.duration_s),
            );
        }
    }
    Ok(())
}

/// The scenario of arm `name`: the floor bench's (the default scenario, the deadline watchdog
/// counting but not latching, the default stale limits) on the default CPU placement: every
/// controller shares the controller's CPU, every plant the plant's.
///
/// ASSUMPTION (bench, emulated arms only): the torque and tracking limits 10x the shipped
/// ones. On this host's bad minutes a 20-35 ms vCPU stall makes the PD law answer stale data
/// with a torque spike (9.5 N m against tau_max 5 N m, measured), which rightly stops a real
/// arm; here it would end an arm's tracking for the rest of the window on every run, and the
/// figures the bench is for (timing and tracking of arms that share a host) with it. The
/// stale-sensor limit and the plant's command timeout stay as shipped, so a plant's death
/// still brakes its arm at once.
fn scenario(req: &ArmsRequest, name: &str) -> Result<Scenario, ToolError> {
    let b = BenchRequest {
        period_us: req.period_us,
        duration_s: req.duration_s.ceil() as u64,
        priority: req.priority,
        ..Default::default()
    };
    let mut s = bench_scenario(&b, name, TriggerMode::Timer, WakeMode::Sleep, false)?;
    s.name = format!("bench-arms-{name}");
    s.timing.duration_s = None;
    let l = &mut s.safety.limits;
    l.tau_max = l.tau_max.map(|t| t.map(|x| x * 10.0));
    l.tracking_error_max_m = l.tracking_error_max_m.map(|x| x * 10.0);
    s.validate(&format!("bench scenario ({name})"))?;
    Ok(s)
}

fn placement(s: &Scenario) -> String {
    let one = |cpu: Option<usize>, prio: Option<u8>| {
        format!(
            "CPU {} FIFO {}",
            cpu.map(|c| c.to_string()).unwrap_or_else(|| "any".into()),
            prio.map(|p| p.to_string()).unwrap_or_else(|| "none".into())
        )
    };
    format!(
        "controller {}, plant {}",
        one(s.rt.controller.cpu, s.rt.controller.fifo_priority),
        one(s.rt.plant.cpu, s.rt.plant.fifo_priority)
    )
}

/// The arms brought up so far: every one is taken down however the bench ends.
struct Arms(Vec<up::Up>);

impl Drop for Arms {
    fn drop(&mut self) {
        for u in &self.0 {
            let _ = down::down(&u.arm);
        }
    }
}

/// Per-arm bookkeeping during the window.
struct Live {
    collector: Option<Collector>,
    starts: u32,
    last_start_ns: u64,
    killed: bool,
    ticks: Vec<(Option<u64>, Option<u64>)>,
}

fn ticks_of(u: &up::Up, plant_dead: bool) -> (Option<u64>, Option<u64>) {
    (
        cpu_ticks(u.controller_pid),
        if plant_dead {
            None
        } else {
            cpu_ticks(u.plant_pid)
        },
    )
}

fn start(arm: &str) -> Result<(), ToolError> {
    let a = ctl::request(arm, "start", Some("default"), None)?;
    if a.accepted {
        Ok(())
    } else {
        Err(ToolError::Service {
            what: format!("start default on {arm}"),
            reason: a.render("start"),
        })
    }
}

/// Runs the bench and writes `bench-arms.json` into its folder.
pub fn run(req: &ArmsRequest) -> Result<(PathBuf, ArmsReport), ToolError> {
    check(req)?;
    let stop = armloop_rt::install_termination_flag()?;
    let dir = match &req.out {
        Some(d) => run_dir::create(Some(d))?,
        None => run_dir::create(Some(
            &PathBuf::from("runs").join(format!("bench-arms-{}", run_dir::utc_timestamp())),
        ))?,
    };
    let shm_used_before = shm_used_bytes();
    let mut scenarios = Vec::new();
    let mut arms = Arms(Vec::new());
    for k in 0..req.arms {
        let name = arm_name(k);
        let s = scenario(req, &name)?;
        let text = format!(
            "# armloop bench --arms {}: arm {k} of {}, the default scenario at {} µs, FIFO {}.\n# The deadline watchdog counts misses but does not latch (the bench reports them); the\n# torque and tracking limits are 10x the shipped ones (host stalls; tools/src/bench/arms.rs).\n{}",
            req.arms,
            req.arms,
            req.period_us,
            req.priority,
            s.to_toml_string()?
        );
        let file = run_dir::write(&dir, &format!("{name}.toml"), &text)?;
        arms.0.push(up::up(Some(file), Some(dir.join(&name)))?);
        scenarios.push(s);
    }
    let mut live: Vec<Live> = Vec::new();
    for u in &arms.0 {
        live.push(Live {
            collector: Some(Collector::start(&u.arm)?),
            starts: 0,
            last_start_ns: 0,
            killed: false,
            ticks: Vec::new(),
        });
    }
    for (u, l) in arms.0.iter().zip(live.iter_mut()) {
        start(&u.arm)?;
        l.starts += 1;
        l.last_start_ns = monotonic_ns();
    }
    // The window opens once every arm tracks.
    let waited = Instant::now();
    loop {
        let all = live.iter().all(|l| {
            l.collector
                .as_ref()
                .is_some_and(|c| c.latest().state == "running")
        });
        if all {
            break;
        }
        if waited.elapsed() > RUNNING_TIMEOUT || stop.is_raised() {
            let states: Vec<String> = arms
                .0
                .iter()
                .zip(&live)
                .map(|(u, l)| {
                    let s = l.collector.as_ref().map(|c| c.latest()).unwrap_or_default();
                    format!("{} {} {}", u.arm, s.state, s.fault)
                })
                .collect();
            return Err(ToolError::RunFailed(format!(
                "not every arm reached `running` within {} s: {}",
                RUNNING_TIMEOUT.as_secs(),
                states.join(", ")
            )));
        }
        std::thread::sleep(TICK);
    }
    let shm_used_up = shm_used_bytes();
    let t0 = monotonic_ns();
    for (u, l) in arms.0.iter().zip(live.iter_mut()) {
        l.ticks.push(ticks_of(u, false));
    }
    let window_ns = (req.duration_s * 1e9) as u64;
    let kill_ns = req.kill_plant.map(|(_, at)| t0 + (at * 1e9) as u64);
    let mut kill: Option<(Kill, u64)> = None;
    loop {
        let now = monotonic_ns();
        if now >= t0 + window_ns || stop.is_raised() {
            break;
        }
        if let (Some((k, at)), Some(t), None) = (req.kill_plant, kill_ns, kill.as_ref()) {
            if now >= t {
                // The others' CPU time at the kill, first, then the kill itself.
                for (u, l) in arms.0.iter().zip(live.iter_mut()) {
                    l.ticks.push(ticks_of(u, false));
                }
                let pid = arms.0[k].plant_pid;
                // SAFETY: kill(2) on the plant this bench started (its pid from `up`).
                unsafe {
                    libc::kill(pid as libc::pid_t, libc::SIGKILL);
                }
                live[k].killed = true;
                kill = Some((
                    Kill {
                        arm: arms.0[k].arm.clone(),
                        at_s: at,
                        plant_pid: pid,
                    },
                    monotonic_ns(),
                ));
            }
        }
        // Loop the trajectory: at its end the arm holds; start it again.
        for (u, l) in arms.0.iter().zip(live.iter_mut()) {
            let Some(latest) = l.collector.as_ref().map(|c| c.latest()) else {
                continue;
            };
            let fresh = latest.received_ns > l.last_start_ns + STALE_STATE_NS;
            if !l.killed && fresh && latest.state == "holding" && start(&u.arm).is_ok() {
                l.starts += 1;
                l.last_start_ns = monotonic_ns();
            }
        }
        std::thread::sleep(TICK);
    }
    let t_end = monotonic_ns();
    let shm_used_end = shm_used_bytes();
    let mut rss = Vec::new();
    for (u, l) in arms.0.iter().zip(live.iter_mut()) {
        l.ticks.push(ticks_of(u, l.killed));
        rss.push((
            rss_kib(u.controller_pid),
            if l.killed { None } else { rss_kib(u.plant_pid) },
        ));
    }
    let mut collected: Vec<Collected> = Vec::new();
    for l in live.iter_mut() {
        match l.collector.take() {
            Some(c) => collected.push(c.finish()?),
            None => collected.push(Collected::default()),
        }
    }
    // Down in order (each controller first); then the reports are complete.
    let ups = std::mem::take(&mut arms.0);
    for u in &ups {
        down::down(&u.arm)?;
    }
    let bounds: Vec<(String, u64, u64)> = match &kill {
        Some((_, tk)) => vec![
            ("before the kill".to_string(), t0, *tk),
            ("after the kill".to_string(), *tk, t_end),
        ],
        None => vec![("window".to_string(), t0, t_end)],
    };
    let tps = ticks_per_s();
    let mut per_arm = Vec::new();
    for (i, u) in ups.iter().enumerate() {
        let c = &collected[i];
        let l = &live[i];
        let budget = scenarios[i].timing.deadline_budget_ns();
        let windows: Vec<WindowFigures> = bounds
            .iter()
            .enumerate()
            .map(|(w, (label, from, to))| {
                let mut f = window(label, &c.samples, *from, *to, budget);
                f.frames_lost = frames_lost_between(&c.statuses, *from, *to);
                let (a, b) = (l.ticks.get(w), l.ticks.get(w + 1));
                let secs = f.seconds;
                let pct = |x: Option<u64>, y: Option<u64>| match (x, y) {
                    (Some(x), Some(y)) => cpu_pct(x, y, tps, secs),
                    _ => None,
                };
                if let (Some(a), Some(b)) = (a, b) {
                    f.controller_cpu_pct = pct(a.0, b.0);
                    f.plant_cpu_pct = pct(a.1, b.1);
                }
                f
            })
            .collect();
        let last = status_at(&c.statuses, t_end);
        per_arm.push(ArmFigures {
            arm: u.arm.clone(),
            dir: u.dir.display().to_string(),
            controller_pid: u.controller_pid,
            plant_pid: u.plant_pid,
            placement: placement(&scenarios[i]),
            starts: l.starts,
            final_state: last.map(|s| s.state.clone()).unwrap_or_default(),
            final_fault: last.map(|s| s.fault.clone()).unwrap_or_default(),
            plant_killed: l.killed,
            windows,
            controller_rss_kib: rss[i].0,
            plant_rss_kib: rss[i].1,
            allocations_in_loop: allocations(&u.dir),
        });
    }
    let report = ArmsReport {
        arms: req.arms,
        period_us: req.period_us,
        duration_s: t_end.saturating_sub(t0) as f64 * 1e-9,
        priority: req.priority,
        host: HostFacts::read(),
        kill: kill.map(|(k, _)| k),
        shm_used_before,
        shm_used_up,
        shm_used_end,
        per_arm,
    };
    let text = serde_json::to_string_pretty(&report).map_err(|e| ToolError::File {
        file: dir.join("bench-arms.json").display().to_string(),
        reason: e.to_string(),
    })?;
    run_dir::write(&dir, "bench-arms.json", &text)?;
    Ok((dir, report))
}

/// `rt.allocations_in_loop` of an arm's controller report.
fn allocations(dir: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(dir.join("controller-report.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["rt"]["allocations_in_loop"].as_u64()
}

/// `armloop bench --arms N`: prints the table; exit 0, or 2 when the bench could not run.
pub fn command(req: &ArmsRequest) -> std::process::ExitCode {
    match run(req) {
        Ok((dir, r)) => {
            print!("{}", super::arms_report::render(&r, &dir));
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("armloop bench --arms: error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req() -> ArmsRequest {
        ArmsRequest {
            arms: 2,
            duration_s: 10.0,
            period_us: 1000,
            priority: 80,
            out: None,
            kill_plant: Some((1, 5.0)),
        }
    }

    #[test]
    fn requests_are_checked_before_anything_starts() {
        assert!(check(&req()).is_ok());
        for (r, flag) in [
            (ArmsRequest { arms: 0, ..req() }, "--arms"),
            (ArmsRequest { arms: 9, ..req() }, "--arms"),
            (
                ArmsRequest {
                    duration_s: 0.0,
                    ..req()
                },
                "--duration",
            ),
            (
                ArmsRequest {
                    kill_plant: Some((2, 5.0)),
                    ..req()
                },
                "--kill-plant",
            ),
            (
                ArmsRequest {
                    kill_plant: Some((1, 10.0)),
                    ..req()
                },
                "--at",
            ),
        ] {
            let e = check(&r).unwrap_err().to_string();
            assert!(e.starts_with(flag), "{e}");
        }
    }

    #[test]
    fn each_arm_has_its_own_name_and_the_stated_placement() {
        let a = scenario(&req(), &arm_name(0)).unwrap();
        let b = scenario(&req(), &arm_name(1)).unwrap();
        assert_eq!(
            (a.arm_name.as_str(), b.arm_name.as_str()),
            ("bench0", "bench1")
        );
        assert_eq!(a.timing.duration_s, None);
        assert_eq!(a.safety.limits.tau_max, Some([50.0, 50.0]));
        assert!((a.safety.limits.tracking_error_max_m.unwrap() - 0.2).abs() < 1e-12);
        assert_eq!(
            placement(&a),
            "controller CPU 1 FIFO 80, plant CPU 0 FIFO 79"
        );
    }
}
