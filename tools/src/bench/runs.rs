//! One bench run: the bare loop, cyclictest, the raw iceoryx2 ping-pong and the armloop
//! daemons in each trigger mode, under the same real-time settings; and the bench's scenario.

use super::{ArmloopRun, BenchRequest, BenchRun};
use crate::bench_loops;
use crate::cyclictest;
use crate::error::ToolError;
use crate::launcher::{self, RunRequest};
use crate::pingpong::{self, PingPongRun};
use crate::run_dir;
use armloop_rt::{RtRequest, TerminationFlag};
use scenarios::{Scenario, TriggerMode, WakeMode};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The bench's scenario: the default one on its own arm name, at the bench's period,
/// duration, priority, trigger and wake-up (a sleep-then-spin one with the default margin).
pub fn bench_scenario(
    req: &BenchRequest,
    arm_name: &str,
    trigger: TriggerMode,
    wake: WakeMode,
    one_core: bool,
) -> Result<Scenario, ToolError> {
    let mut s = Scenario::builtin(scenarios::DEFAULT_SCENARIO)?;
    s.name = format!("bench-{}-{}", trigger.as_str(), wake.as_str());
    s.description = format!(
        "armloop bench: the default scenario at {} µs, {} trigger, {} wake-up",
        req.period_us,
        trigger.as_str(),
        wake.as_str()
    );
    s.arm_name = arm_name.to_string();
    s.timing.period_us = req.period_us;
    s.timing.duration_s = Some(req.duration_s as f64);
    s.timing.deadline_budget_us = None;
    s.timing.trigger = trigger;
    s.timing.wake = wake;
    // The controller one above the plant in every mode. Giving the plant (the initiator in
    // sensor mode) the higher priority, as the raw ping-pong's ping has, lets the plant preempt
    // the controller right after each command: it bought no round trip and cost the
    // controller's execution time when measured (README "What to expect").
    s.rt.controller.fifo_priority = Some(req.priority);
    s.rt.plant.fifo_priority = Some(req.priority.saturating_sub(1).max(1));
    if one_core {
        s.rt.plant.cpu = s.rt.controller.cpu;
    }
    // The default sensor stale limit and command timeout (times, the same at every rate).
    s.safety.sensor_stale_s = None;
    s.plant.command_timeout_s = None;
    // ASSUMPTION (bench): the deadline watchdog counts but never latches, so a burst of misses
    // (a host stall at 10 kHz) is measured and reported instead of ending the run.
    let period_s = s.timing.period_ns() as f64 * 1e-9;
    s.safety.deadline.window_s = 4096.0 * period_s;
    s.safety.deadline.max_late_in_window_s = 4095.0 * period_s;
    s.safety.deadline.max_late_s = 60.0;
    s.validate(&format!("bench scenario ({arm_name})"))?;
    Ok(s)
}

fn run_armloop(
    req: &BenchRequest,
    dir: &Path,
    arm: &str,
    (trigger, wake): (TriggerMode, WakeMode),
    one_core: bool,
) -> Result<ArmloopRun, ToolError> {
    let s = bench_scenario(req, arm, trigger, wake, one_core)?;
    std::fs::create_dir_all(dir).map_err(|e| ToolError::File {
        file: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    let text = format!(
        "# armloop bench scenario: the default scenario at {} µs, {} trigger, {} wake-up{}, {} s, FIFO {}.\n# Sensor stale limit and command timeout: the 100 ms defaults (they ride out vCPU stalls);\n# the deadline watchdog counts misses but does not latch (the bench reports them).\n{}",
        req.period_us,
        trigger.as_str(),
        wake.as_str(),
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
        loop_cpu_share: sum.rt.loop_cpu_share,
        wake: sum.rt.wake.clone(),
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
        housekeeping_cpus: None,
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
pub(super) fn run_once(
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
    let probe = super::load::LoadProbe::start();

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

    let armloop_case =
        |what: &str, tag: &str, short: &str, mode: (TriggerMode, WakeMode), one_core: bool| {
            eprintln!(
                "armloop bench: run {}/{}: (c) armloop, {what}, {} s",
                k + 1,
                req.runs,
                req.duration_s
            );
            run_armloop(
                req,
                &dir.join(format!("run{k}-{tag}")),
                &format!("bench-{short}-{pid}-{k}"),
                mode,
                one_core,
            )
        };
    let timer = armloop_case(
        "timer trigger",
        "timer",
        "t",
        (TriggerMode::Timer, WakeMode::Sleep),
        false,
    )?;
    let timer_spin = armloop_case(
        "timer trigger, sleep-then-spin wake-up",
        "timer-spin",
        "ts",
        (TriggerMode::Timer, WakeMode::SleepSpin),
        false,
    )?;
    let sensor = armloop_case(
        "sensor trigger",
        "sensor",
        "s",
        (TriggerMode::Sensor, WakeMode::Sleep),
        false,
    )?;
    let sensor_one_core = armloop_case(
        "sensor trigger on one core",
        "sensor-1core",
        "s1",
        (TriggerMode::Sensor, WakeMode::Sleep),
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
        timer_spin,
        sensor,
        sensor_one_core,
        steps,
        load: probe.finish(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bench_scenario_is_valid_at_both_ends_of_the_range() {
        for period_us in [100, 1000, 10_000] {
            let req = BenchRequest {
                period_us,
                ..BenchRequest::default()
            };
            let s = bench_scenario(
                &req,
                "bench-test",
                TriggerMode::Sensor,
                WakeMode::Sleep,
                true,
            )
            .unwrap();
            bench_scenario(
                &req,
                "bench-test",
                TriggerMode::Timer,
                WakeMode::SleepSpin,
                false,
            )
            .expect("the default spin margin is valid at every bench period");
            assert_eq!(s.rt.plant.cpu, s.rt.controller.cpu);
            assert_eq!(s.timing.period_us, period_us);
            assert_eq!(s.timing.trigger, TriggerMode::Sensor);
            let stale = controller::cycle::watchdog_config(&s.safety, s.timing.period_ns())
                .sensor_stale_cycles;
            assert!(
                (u64::from(stale) * period_us) as f64 * 1e-6
                    >= scenarios::DEFAULT_SENSOR_STALE_S - 1e-9
            );
        }
    }
}
