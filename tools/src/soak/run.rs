//! One soak from start to end: `armloop up` (service::up), the subscriber thread, `start`
//! again whenever the trajectory ended, resource samples, a latched fault judged (a host
//! stall: re-arm and start again; anything else: the soak ends with it), then `armloop down`
//! (service::down), the daemons' reports read, and the soak report written.

use super::judge::{self, FaultSeen, Judged, Sample};
use super::report::{DaemonFigures, SoakReport};
use super::track::Tracker;
use super::{sample, watch, SoakRequest};
use crate::error::ToolError;
use crate::launcher::{resolve_scenario, RunRequest};
use crate::run_dir;
use crate::service::{ctl, down, up};
use armloop_rt::{Clock, MonotonicClock, TerminationFlag};
use ipc_types::ServiceState;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often the soak looks at the arm's state.
const TICK: Duration = Duration::from_millis(20);
/// A fault is judged this long after the controller reached `faulted`, so that the frames
/// that show a stall (sent once the stalled daemon ran again) have arrived.
const JUDGE_AFTER: Duration = Duration::from_millis(500);
/// A stalled plant shows its stall only once it runs again: the judgement waits for a
/// sensor frame sampled after the fault, this long at most.
const WAIT_FOR_PLANT: Duration = Duration::from_secs(10);
/// A re-arm is refused while the arm still moves after the brake: retried for this long.
const REARM_FOR: Duration = Duration::from_secs(10);
/// A `start` that fails this many times in a row ends the soak.
const START_TRIES: u32 = 5;

/// A soak's outcome: the report and the folder it is in.
pub struct SoakOutcome {
    pub report: SoakReport,
    pub dir: PathBuf,
}

struct Soak {
    arm: String,
    trajectory: String,
    t0: Instant,
    log: Vec<String>,
}

impl Soak {
    fn say(&mut self, line: String) {
        let line = format!("{:.1} s: {line}", self.t0.elapsed().as_secs_f64());
        eprintln!("armloop soak: {line}");
        self.log.push(line);
    }

    fn start(&mut self) -> Result<(), String> {
        match ctl::request(&self.arm, "start", Some(&self.trajectory), None) {
            Ok(a) if a.accepted => Ok(()),
            Ok(a) => Err(a.render("start")),
            Err(e) => Err(e.to_string()),
        }
    }

    /// Re-arms, retrying while the arm is still settling; the refusal if it never takes.
    fn rearm(&mut self) -> Result<(), String> {
        let until = Instant::now() + REARM_FOR;
        loop {
            let why = match ctl::request(&self.arm, "rearm", None, None) {
                Ok(a) if a.accepted => return Ok(()),
                Ok(a) => a.render("rearm"),
                Err(e) => e.to_string(),
            };
            if Instant::now() > until {
                return Err(why);
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

/// Runs the soak `req`; `stop` (SIGINT/SIGTERM) ends it early, still with `down` and a report.
pub fn run(req: &SoakRequest, stop: &TerminationFlag) -> Result<SoakOutcome, ToolError> {
    let (scenario, file) = resolve_scenario(&RunRequest {
        scenario: req.scenario.clone(),
        duration_s: None,
        out: None,
    })?;
    let dir = run_dir::create(req.out.as_deref())?;
    let run = dir.join("run");
    let trajectory = match &req.scenario {
        Some(p) => std::fs::canonicalize(p)
            .unwrap_or_else(|_| p.clone())
            .display()
            .to_string(),
        None => scenarios::DEFAULT_SCENARIO.to_string(),
    };
    let shm_prefix = ipc_types::ipc_prefix(&ipc_types::ipc_root()?);
    let period_ns = scenario.timing.period_ns();
    let arm = up::up(req.scenario.clone(), Some(run.clone()))?;
    let mut clock = MonotonicClock;
    let t0_ns = clock.now_ns();
    let mut soak = Soak {
        arm: arm.arm.clone(),
        trajectory: trajectory.clone(),
        t0: Instant::now(),
        log: Vec::new(),
    };
    soak.say(format!(
        "{} up (controller pid {}, {} pid {}), run folder {}",
        arm.arm,
        arm.controller_pid,
        arm.plant,
        arm.plant_pid,
        run.display()
    ));
    let tracker = Arc::new(Mutex::new(Tracker::new(
        t0_ns,
        (req.window_s * 1e9) as u64,
        period_ns,
    )?));
    let watch_stop = TerminationFlag::detached();
    let watcher = match watch::spawn(&arm.arm, Arc::clone(&tracker), watch_stop.clone()) {
        Ok(w) => w,
        Err(e) => {
            let _ = down::down(&arm.arm);
            return Err(e);
        }
    };
    let mut samples: Vec<Sample> = Vec::new();
    let mut faults: Vec<FaultSeen> = Vec::new();
    let mut ended_early: Option<String> = None;
    let mut starts = 0u64;
    let mut start_failures = 0u32;
    // Status frames older than this soak time predate our last request.
    let mut act_after_s = 0.0;
    let mut faulted_since: Option<Instant> = None;
    let mut next_sample = Instant::now();
    let end = soak.t0 + Duration::from_secs_f64(req.duration_s);
    while Instant::now() < end {
        if stop.is_raised() {
            ended_early = Some("interrupted (SIGINT or SIGTERM)".to_string());
            break;
        }
        let now_s = soak.t0.elapsed().as_secs_f64();
        if Instant::now() >= next_sample {
            samples.push(sample::take(
                now_s,
                arm.controller_pid,
                arm.plant_pid,
                &shm_prefix,
                &run,
            ));
            next_sample += Duration::from_secs_f64(req.sample_s);
        }
        if !up::alive(arm.controller_pid) {
            ended_early = Some(format!(
                "the controller (pid {}) exited",
                arm.controller_pid
            ));
            soak.say(ended_early.clone().unwrap_or_default());
            break;
        }
        let status = tracker.lock().ok().and_then(|t| t.status().cloned());
        let Some(status) = status.filter(|s| s.t_s > act_after_s) else {
            std::thread::sleep(TICK);
            continue;
        };
        match status.state {
            ServiceState::Stopping => {}
            ServiceState::Faulted => {
                let since = *faulted_since.get_or_insert_with(Instant::now);
                if since.elapsed() < JUDGE_AFTER {
                    std::thread::sleep(TICK);
                    continue;
                }
                let Ok(t) = tracker.lock() else { break };
                // The fault's own event, the newest of its name since the last re-arm.
                let ev = t
                    .events
                    .iter()
                    .rev()
                    .find(|e| e.kind == status.fault && e.t_s >= act_after_s - 1.0);
                let (t_s, reason) =
                    ev.map_or((status.t_s, String::new()), |e| (e.t_s, e.reason.clone()));
                let alive = status.plant_alive && up::alive(arm.plant_pid);
                let plant_ran = t.last_sensor_s().is_some_and(|s| s > t_s);
                if alive && !plant_ran && since.elapsed() < WAIT_FOR_PLANT {
                    drop(t);
                    std::thread::sleep(TICK);
                    continue;
                }
                faulted_since = None;
                let mut f = judge::classify(&status.fault, &reason, t_s, alive, &t.stalls);
                drop(t);
                soak.say(format!(
                    "fault {} at {:.1} s ({}): {}",
                    f.fault, f.t_s, f.reason, f.cause
                ));
                if f.host_stall.is_none() {
                    ended_early = Some(format!("fault {} at {:.1} s: {}", f.fault, f.t_s, f.cause));
                    faults.push(f);
                    break;
                }
                match soak.rearm() {
                    Ok(()) => {
                        f.rearmed = true;
                        soak.say("re-armed (a host stall caused the fault)".to_string());
                        faults.push(f);
                    }
                    Err(why) => {
                        ended_early = Some(format!("re-arm after {} refused: {why}", f.fault));
                        soak.say(ended_early.clone().unwrap_or_default());
                        faults.push(f);
                        break;
                    }
                }
                act_after_s = soak.t0.elapsed().as_secs_f64() + 0.3;
            }
            ServiceState::Braked | ServiceState::Holding => match soak.start() {
                Ok(()) => {
                    starts += 1;
                    start_failures = 0;
                    act_after_s = soak.t0.elapsed().as_secs_f64() + 0.3;
                }
                Err(why) => {
                    start_failures += 1;
                    soak.say(format!("start refused: {why}"));
                    if start_failures >= START_TRIES {
                        ended_early = Some(format!("start refused {START_TRIES} times: {why}"));
                        break;
                    }
                    act_after_s = soak.t0.elapsed().as_secs_f64() + 1.0;
                }
            },
            ServiceState::Approaching | ServiceState::Running => {}
        }
        std::thread::sleep(TICK);
    }
    let ran_s = soak.t0.elapsed().as_secs_f64();
    // The windows end here, at most at the asked length (the last tick overshoots it by a
    // few ms, which would make a sliver of a window of its own).
    let end_ns = clock.now_ns().min(t0_ns + (req.duration_s * 1e9) as u64);
    samples.push(sample::take(
        ran_s,
        arm.controller_pid,
        arm.plant_pid,
        &shm_prefix,
        &run,
    ));
    match down::down(&arm.arm) {
        Ok(v) => soak.say(format!("down: stopped {} daemons", v.len())),
        Err(e) => soak.say(format!("down failed: {e}")),
    }
    watch_stop.raise();
    let _ = watcher.join();
    let daemons = daemon_figures(&run);
    let t = tracker.lock().map_err(|_| ToolError::Service {
        what: "armloop soak".to_string(),
        reason: "its subscriber thread panicked".to_string(),
    })?;
    let losses = judge::explain(&t.losses, &t.stalls, &t.events, period_ns);
    let settle_s = judge::settle_s(req.duration_s);
    let verdicts = judge::verdicts(&Judged {
        samples: &samples,
        settle_s,
        disk_limit_bytes: req.disk_limit_bytes,
        controller_allocations: daemons.controller_allocations_in_loop,
        plant_allocations: daemons.plant_allocations_in_loop,
        losses: &losses,
        faults: &faults,
        ended_early: ended_early.as_deref(),
    });
    let windows = t.summaries(end_ns);
    let report = SoakReport {
        arm: arm.arm.clone(),
        scenario: file,
        trajectory,
        run_dir: run.display().to_string(),
        duration_s: req.duration_s,
        ran_s,
        window_s: req.window_s,
        sample_s: req.sample_s,
        settle_s,
        disk_limit_bytes: req.disk_limit_bytes,
        wakeup_source: format!(
            "from the telemetry frames the soak received on {} (every cycle's own wake-up; the frames it missed are counted as soak missed, not lost by the loop)",
            ipc_types::service_name(&arm.arm, ipc_types::ServiceKind::Telemetry)
        ),
        starts,
        telemetry_frames: windows.iter().map(|w| w.telemetry_frames).sum(),
        soak_missed_frames: windows.iter().map(|w| w.soak_missed).sum(),
        status_frames: t.status_frames,
        sensor_frames_seen: t.sensor_frames,
        dropped: t.dropped,
        daemons,
        windows,
        samples,
        losses,
        faults,
        stalls: t.stalls.clone(),
        events: t.events.clone(),
        log: soak.log,
        pass: verdicts.iter().all(|v| v.pass),
        ended_early,
        verdicts,
    };
    let json = serde_json::to_string_pretty(&report).map_err(|e| ToolError::File {
        file: dir.join("soak-report.json").display().to_string(),
        reason: e.to_string(),
    })?;
    run_dir::write(&dir, "soak-report.json", &json)?;
    run_dir::write(&dir, "soak-report.md", &super::report::markdown(&report))?;
    Ok(SoakOutcome { report, dir })
}

fn json_file(path: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

/// The figures of `controller-report.json` and `plant-report.json` in `run` (read as JSON
/// values, so fields another version adds or lacks change nothing here).
pub fn daemon_figures(run: &Path) -> DaemonFigures {
    let c = json_file(&run.join("controller-report.json"));
    let p = json_file(&run.join("plant-report.json"));
    let u = |v: &Option<Value>, ptr: &str| v.as_ref()?.pointer(ptr)?.as_u64();
    let f = |v: &Option<Value>, ptr: &str| v.as_ref()?.pointer(ptr)?.as_f64();
    DaemonFigures {
        controller_report: c.is_some(),
        plant_report: p.is_some(),
        cycles: u(&c, "/cycles"),
        controller_allocations_in_loop: u(&c, "/rt/allocations_in_loop"),
        plant_allocations_in_loop: u(&p, "/driver/allocations_in_loop"),
        controller_skipped_releases: u(&c, "/timing/skipped_releases"),
        plant_skipped_releases: u(&p, "/driver/skipped_releases"),
        deadline_misses: u(&c, "/timing/deadline_misses"),
        sensor_frames_lost: u(&c, "/ipc/sensor_frames_lost"),
        command_frames_lost: u(&c, "/ipc/command_frames_lost"),
        telemetry_dropped: u(&c, "/ipc/telemetry_dropped"),
        controller_wakeup_max_us: f(&c, "/timing/wakeup_latency_us/max"),
        plant_tick_max_us: f(&p, "/driver/tick_latency_us/max"),
    }
}
