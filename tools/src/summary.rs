//! `summary.json`: one run's headline figures, merged from the controller's and the plant's
//! reports, and the short text a person reads at the end of `armloop run`.

use armloop_rt::{EventRecord, Percentiles};
use controller::ControllerReport;
use plant_emulator::report::PlantReport;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// `timing.*`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TimingSection {
    pub wakeup_latency_us: Percentiles,
    pub execution_us: Percentiles,
    pub round_trip_us: Percentiles,
    pub sensor_to_command_us: Percentiles,
    pub plant_tick_latency_us: Option<Percentiles>,
    pub deadline_budget_us: f64,
    pub deadline_misses: u64,
    pub skipped_releases: u64,
    pub plant_skipped_releases: Option<u64>,
    /// What released the controller's cycles: "timer" or "sensor".
    #[serde(default)]
    pub trigger: String,
}

/// `ipc.*`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IpcSection {
    pub sensor_frames: u64,
    pub command_frames: u64,
    /// Gaps in the sequence numbers seen by each receiver, both channels together.
    pub frames_lost: u64,
    pub sensor_frames_lost: u64,
    pub command_frames_lost: u64,
    pub invalid_frames: u64,
    pub telemetry_rows: u64,
    pub telemetry_dropped: u64,
}

/// `rt.*` (the controller's loop thread).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RtSection {
    pub policy: String,
    pub priority: i32,
    pub cpu: Option<usize>,
    pub memory_locked: bool,
    pub cpu_dma_latency_held: bool,
    pub kernel_preempt: String,
    pub allocations_in_loop: u64,
    pub pool_allocations_in_loop: u64,
    pub degraded: Vec<String>,
    pub plant_policy: Option<String>,
}

/// `safety.*`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SafetySection {
    pub events: Vec<EventRecord>,
    pub fault: Option<String>,
}

/// The whole summary.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    pub scenario: String,
    /// "hil" (two daemons over iceoryx2) or "offline" (lockstep, one process).
    pub mode: String,
    pub law: String,
    pub velocity_estimator: String,
    pub period_us: u64,
    pub cycles: u64,
    pub duration_s: f64,
    pub end_reason: String,
    pub tracking: controller::tracking::TrackingSummary,
    pub timing: TimingSection,
    pub ipc: IpcSection,
    pub rt: RtSection,
    pub safety: SafetySection,
    /// Exit status of each daemon (HIL runs).
    pub processes: BTreeMap<String, ProcessInfo>,
}

/// One daemon of a HIL run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProcessInfo {
    pub pid: Option<u32>,
    pub exit_code: Option<i32>,
}

/// Merges the two reports (the plant's may be missing if it died).
pub fn build(
    c: &ControllerReport,
    p: Option<&PlantReport>,
    mode: &str,
    processes: BTreeMap<String, ProcessInfo>,
) -> Summary {
    let mut events = c.safety.events.clone();
    if let Some(p) = p {
        events.extend(p.driver.events.iter().cloned());
    }
    events.sort_by_key(|e| e.t_ns);
    let command_frames_lost = p
        .map(|p| p.driver.command_frames_lost)
        .unwrap_or(c.ipc.command_frames_lost);
    Summary {
        scenario: c.scenario.clone(),
        mode: mode.to_string(),
        law: c.law.clone(),
        velocity_estimator: c.velocity_estimator.clone(),
        period_us: c.period_us,
        cycles: c.cycles,
        duration_s: c.duration_s,
        end_reason: c.end_reason.clone(),
        tracking: c.tracking,
        timing: TimingSection {
            wakeup_latency_us: c.timing.wakeup_latency_us,
            execution_us: c.timing.execution_us,
            round_trip_us: p
                .map(|p| p.driver.round_trip_us)
                .unwrap_or(c.timing.round_trip_us),
            sensor_to_command_us: c.timing.sensor_to_command_us,
            plant_tick_latency_us: p.map(|p| p.driver.tick_latency_us),
            deadline_budget_us: c.timing.deadline_budget_us,
            deadline_misses: c.timing.deadline_misses,
            skipped_releases: c.timing.skipped_releases,
            plant_skipped_releases: p.map(|p| p.driver.skipped_releases),
            trigger: c.timing.trigger.clone(),
        },
        ipc: IpcSection {
            sensor_frames: c.ipc.sensor_frames,
            command_frames: c.ipc.command_frames,
            frames_lost: c.ipc.sensor_frames_lost + command_frames_lost,
            sensor_frames_lost: c.ipc.sensor_frames_lost,
            command_frames_lost,
            invalid_frames: c.ipc.invalid_frames
                + p.map(|p| p.driver.invalid_commands).unwrap_or(0),
            telemetry_rows: c.ipc.telemetry_rows,
            telemetry_dropped: c.ipc.telemetry_dropped,
        },
        rt: RtSection {
            policy: c.rt.obtained.policy.clone(),
            priority: c.rt.obtained.priority,
            cpu: c.rt.obtained.cpu,
            memory_locked: c.rt.obtained.memory_locked,
            cpu_dma_latency_held: c.rt.obtained.cpu_dma_latency_held,
            kernel_preempt: c.rt.obtained.kernel_preempt.clone(),
            allocations_in_loop: c.rt.allocations_in_loop,
            pool_allocations_in_loop: c.rt.pool_allocations_in_loop,
            degraded: c.rt.obtained.degraded.clone(),
            plant_policy: p.map(|p| p.driver.rt.policy.clone()),
        },
        safety: SafetySection {
            events,
            fault: c.safety.fault.clone(),
        },
        processes,
    }
}

fn q(label: &str, x: &Percentiles) -> String {
    format!(
        "  {label:<18} p50 {:>7.1}  p99 {:>7.1}  p99.9 {:>7.1}  max {:>8.1} µs\n",
        x.p50, x.p99, x.p999, x.max
    )
}

/// The text printed at the end of a run.
pub fn render(s: &Summary, dir: &str) -> String {
    let mm = |m: f64| m * 1e3;
    let t = &s.tracking;
    let mut out = format!(
        "armloop {}: {} ({}, {} µs period, {} trigger, {} cycles, {:.2} s) → {dir}\n",
        s.mode,
        s.scenario,
        s.law,
        s.period_us,
        if s.timing.trigger.is_empty() {
            "timer"
        } else {
            s.timing.trigger.as_str()
        },
        s.cycles,
        s.duration_s
    );
    out += &format!(
        "  tracking           rms {:.3} mm, max {:.3} mm; x {:+.3} ± {:.3} mm, y {:+.3} ± {:.3} mm (mean ± std)\n",
        mm(t.rms_error_m),
        mm(t.max_error_m),
        mm(t.x_err_mean_m),
        mm(t.x_std_m),
        mm(t.y_err_mean_m),
        mm(t.y_std_m)
    );
    out += &q("wake-up latency", &s.timing.wakeup_latency_us);
    out += &q("execution", &s.timing.execution_us);
    out += &q("sensor→command", &s.timing.sensor_to_command_us);
    out += &q("round trip", &s.timing.round_trip_us);
    out += &format!(
        "  deadlines          {} missed (budget {} µs), {} releases skipped\n",
        s.timing.deadline_misses, s.timing.deadline_budget_us, s.timing.skipped_releases
    );
    out += &format!(
        "  ipc                {} sensor / {} command frames, {} lost; {} telemetry rows\n",
        s.ipc.sensor_frames, s.ipc.command_frames, s.ipc.frames_lost, s.ipc.telemetry_rows
    );
    out += &format!(
        "  real-time          {} {} on CPU {}, memory {}, cpu_dma_latency {}, kernel {}\n  allocations        {} from the heap in the loop; {} iceoryx2 sample states from the real-time pool\n",
        s.rt.policy,
        s.rt.priority,
        s.rt.cpu.map(|c| c.to_string()).unwrap_or_else(|| "-".to_string()),
        if s.rt.memory_locked { "locked" } else { "NOT locked" },
        if s.rt.cpu_dma_latency_held { "held at 0" } else { "not held" },
        s.rt.kernel_preempt,
        s.rt.allocations_in_loop,
        s.rt.pool_allocations_in_loop
    );
    for d in &s.rt.degraded {
        out += &format!("  DEGRADED           {d}\n");
    }
    if s.safety.events.is_empty() {
        out += "  safety             no events\n";
    } else {
        out += &format!("  safety             {} events:\n", s.safety.events.len());
        for e in s.safety.events.iter().take(10) {
            out += &format!(
                "    t={} ns {} {}: {}\n",
                e.t_ns, e.source, e.kind, e.reason
            );
        }
    }
    out
}
