//! `summary.json`: one run's headline figures, merged from the controller's and the driver's
//! reports (plant-emulator's `plant-report.json` or hw-driver's `hw-driver-report.json`, with
//! the emulated bus's `bus-truth.json`), and the short text a person reads at the end of
//! `armloop run`.

use armloop_rt::{EventRecord, Percentiles};
use controller::ControllerReport;
use hw_driver::DriverReport;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// `hardware.*`: what served the arm when it was not the plant emulator (issue 12).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HardwareSection {
    /// The `[hardware]` backend: "dynamixel" or "replay".
    pub backend: String,
    /// `hw-driver-report.json` was found and read.
    pub report_found: bool,
    /// The driver's bus report as it wrote it (bus time per cycle, read deadline, counters,
    /// events), for a bus backend.
    pub bus: Option<serde_json::Value>,
    /// The driver's per-cycle bus round trip, from `bus_round_trip.hlog` (µs).
    pub bus_round_trip_us: Option<Percentiles>,
    /// The emulated servo bus's truth (`bus-truth.json`), with `--emulate-bus`.
    pub bus_truth: Option<serde_json::Value>,
}

/// The driver's report file of `hw-driver`.
pub const HW_DRIVER_REPORT: &str = "hw-driver-report.json";
/// The emulated bus's truth file.
pub const BUS_TRUTH: &str = "bus-truth.json";
/// The driver's bus round-trip interval log's figure name.
pub const BUS_ROUND_TRIP: &str = "bus_round_trip";

fn json_file(path: &Path) -> Option<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

/// Reads what `hw-driver` (backend `backend`) and the emulated bus left in `dir`: the hardware
/// section and the driver loop's report (None if the driver wrote none).
pub fn read_hw_driver(
    dir: &Path,
    backend: &str,
) -> Option<(HardwareSection, Option<DriverReport>)> {
    let report = json_file(&dir.join(HW_DRIVER_REPORT));
    let driver = report
        .as_ref()
        .and_then(|r| r.get("driver"))
        .and_then(|d| serde_json::from_value::<DriverReport>(d.clone()).ok());
    let bus = report
        .as_ref()
        .and_then(|r| r.get("bus"))
        .filter(|b| !b.is_null())
        .cloned();
    let hlog = dir.join(armloop_rt::hlog_file_name(BUS_ROUND_TRIP));
    let bus_round_trip_us = armloop_rt::read_hlog(&hlog)
        .ok()
        .map(|d| Percentiles::of_ns(&d.total))
        .filter(|q| q.count > 0);
    Some((
        HardwareSection {
            backend: backend.to_string(),
            report_found: report.is_some(),
            bus,
            bus_round_trip_us,
            bus_truth: json_file(&dir.join(BUS_TRUTH)),
        },
        driver,
    ))
}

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

/// A daemon's own wake-up latency at or above this is the host stopping it, not the loop's
/// jitter (µs): this VM's hypervisor stops a vCPU for 3-10 ms every few hundred ms and for
/// tens of ms on bad minutes (MACHINE-NOTES.md), while a healthy loop wakes within 0.1 ms.
pub const HOST_STALL_US: f64 = 20_000.0;

impl TimingSection {
    /// Evidence that the host stopped either daemon (see [`host_stall`]).
    pub fn host_stall(&self) -> Option<String> {
        host_stall(
            self.wakeup_latency_us.max,
            self.plant_tick_latency_us.map_or(0.0, |p| p.max),
        )
    }
}

/// Evidence that the host stopped either daemon for [`HOST_STALL_US`] or more, from their own
/// worst wake-up latencies (µs), as a sentence; `None` if neither side saw such a stall.
pub fn host_stall(controller_wakeup_max_us: f64, plant_tick_max_us: f64) -> Option<String> {
    let (ctl, plant) = (controller_wakeup_max_us, plant_tick_max_us);
    (ctl.max(plant) >= HOST_STALL_US).then(|| {
        format!("host stall: controller wake-up max {ctl:.0} µs, plant tick max {plant:.0} µs")
    })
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
    /// The controller loop thread's CPU time over its wall time (fraction of one core).
    #[serde(default)]
    pub loop_cpu_share: f64,
    /// How the controller's loop waited for its releases: "sleep" or "sleep_spin <µs> us".
    #[serde(default)]
    pub wake: String,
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
    /// The hardware driver and bus, when `hw-driver` served the arm (absent: the emulator).
    #[serde(default)]
    pub hardware: Option<HardwareSection>,
    /// The controller's provenance (version, commit, scenario hash, start: README, "The run
    /// folder"); absent from older summaries and offline runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<armloop_rt::Provenance>,
}

/// One daemon of a HIL run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProcessInfo {
    pub pid: Option<u32>,
    pub exit_code: Option<i32>,
}

/// Merges the controller's report with the driver loop's (`p`: from `plant-report.json` or
/// `hw-driver-report.json`; missing if the driver died). `hardware` is left None.
pub fn build(
    c: &ControllerReport,
    p: Option<&DriverReport>,
    mode: &str,
    processes: BTreeMap<String, ProcessInfo>,
) -> Summary {
    let mut events = c.safety.events.clone();
    if let Some(p) = p {
        events.extend(p.events.iter().cloned());
    }
    events.sort_by_key(|e| e.t_ns);
    let command_frames_lost = p
        .map(|p| p.counts.command_frames_lost)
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
            round_trip_us: p.map(|p| p.round_trip_us).unwrap_or(c.timing.round_trip_us),
            sensor_to_command_us: c.timing.sensor_to_command_us,
            plant_tick_latency_us: p.map(|p| p.tick_latency_us),
            deadline_budget_us: c.timing.deadline_budget_us,
            deadline_misses: c.timing.deadline_misses,
            skipped_releases: c.timing.skipped_releases,
            plant_skipped_releases: p.map(|p| p.counts.skipped_releases),
            trigger: c.timing.trigger.clone(),
        },
        ipc: IpcSection {
            sensor_frames: c.ipc.sensor_frames,
            command_frames: c.ipc.command_frames,
            frames_lost: c.ipc.sensor_frames_lost + command_frames_lost,
            sensor_frames_lost: c.ipc.sensor_frames_lost,
            command_frames_lost,
            invalid_frames: c.ipc.invalid_frames
                + p.map(|p| p.counts.invalid_commands).unwrap_or(0),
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
            loop_cpu_share: c.rt.loop_cpu_share,
            wake: c.rt.wake.clone(),
            degraded: c.rt.obtained.degraded.clone(),
            plant_policy: p.map(|p| p.rt.policy.clone()),
        },
        safety: SafetySection {
            events,
            fault: c.safety.fault.clone(),
        },
        processes,
        hardware: None,
        provenance: c.provenance.clone(),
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
    if !s.rt.wake.is_empty() {
        out += &format!(
            "  loop CPU           {:.1} % of a core (wake: {})\n",
            100.0 * s.rt.loop_cpu_share,
            s.rt.wake
        );
    }
    for d in &s.rt.degraded {
        out += &format!("  DEGRADED           {d}\n");
    }
    if let Some(h) = &s.hardware {
        out += &hardware_lines(h);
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

/// The `hardware` lines of the end-of-run text: the backend, the bus time and round trip,
/// the bus counters, and each emulated servo's torque at the end.
fn hardware_lines(h: &HardwareSection) -> String {
    let mut out = format!(
        "  hardware           backend {}{}\n",
        h.backend,
        if h.report_found {
            ""
        } else {
            " (no hw-driver-report.json)"
        }
    );
    let field = |v: &serde_json::Value, k: &str| v.get(k).map(|x| x.to_string());
    if let Some(bus) = &h.bus {
        let bus_us = bus.get("bus_us_per_cycle").and_then(|v| v.as_f64());
        let deadline = bus.get("read_deadline_us").and_then(|v| v.as_f64());
        if let (Some(b), Some(d)) = (bus_us, deadline) {
            out += &format!(
                "  bus time           {b:.1} µs per cycle computed at start; read deadline {d:.1} µs\n"
            );
        }
        let counts: Vec<String> = ["timeouts", "corrupt_packets", "status_errors", "alerts"]
            .iter()
            .filter_map(|k| field(bus, k).map(|v| format!("{v} {}", k.replace('_', " "))))
            .collect();
        if !counts.is_empty() {
            out += &format!("  bus errors         {}\n", counts.join(", "));
        }
        if let Some(f) = bus.get("fault").and_then(|f| f.as_str()) {
            out += &format!("  bus FAULT          {f}\n");
        }
    }
    if let Some(q) = &h.bus_round_trip_us {
        out += &format!(
            "  bus round trip     p50 {:>7.1}  p99 {:>7.1}  p99.9 {:>7.1}  max {:>8.1} µs ({} cycles)\n",
            q.p50, q.p99, q.p999, q.max, q.count
        );
    }
    let servos = h
        .bus_truth
        .as_ref()
        .and_then(|t| t.get("servos"))
        .and_then(|s| s.as_array());
    if let Some(servos) = servos {
        let each: Vec<String> = servos
            .iter()
            .map(|s| {
                let id = field(s, "id").unwrap_or_else(|| "?".to_string());
                let on = s.get("torque_enabled").and_then(|v| v.as_bool());
                let why = s.get("torque_off_reason").and_then(|v| v.as_str());
                match (on, why) {
                    (Some(true), _) => format!("id {id} torque ON"),
                    (_, Some(why)) => format!("id {id} torque off ({why})"),
                    _ => format!("id {id} torque off"),
                }
            })
            .collect();
        out += &format!("  emulated servos    at the end: {}\n", each.join(", "));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hardware_lines_name_the_bus_figures_and_a_servo_left_with_torque() {
        let h = HardwareSection {
            backend: "dynamixel".to_string(),
            report_found: true,
            bus: Some(serde_json::json!({
                "bus_us_per_cycle": 212.5, "read_deadline_us": 600.0,
                "timeouts": 3, "corrupt_packets": 0, "status_errors": 1, "alerts": 0,
                "fault": null, "port": "/dev/pts/3"
            })),
            bus_round_trip_us: None,
            bus_truth: Some(serde_json::json!({"servos": [
                {"id": 1, "torque_enabled": false, "torque_off_reason": "instruction"},
                {"id": 2, "torque_enabled": true, "torque_off_reason": null}
            ]})),
        };
        let text = hardware_lines(&h);
        assert!(
            text.contains("212.5 µs per cycle") && text.contains("600.0 µs"),
            "{text}"
        );
        assert!(
            text.contains("3 timeouts") && text.contains("1 status errors"),
            "{text}"
        );
        assert!(!text.contains("FAULT"), "{text}");
        assert!(text.contains("id 1 torque off (instruction)"), "{text}");
        assert!(text.contains("id 2 torque ON"), "{text}");
    }
}
