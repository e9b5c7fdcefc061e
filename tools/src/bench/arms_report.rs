//! `bench-arms.json` and the table `armloop bench --arms N` prints: per arm and per window
//! (the whole run, or before and after the killed plant's death), side by side.

use super::arms_stats::WindowFigures;
use armloop_rt::HostFacts;
use serde::Serialize;
use std::path::Path;

/// The plant that was killed, and when.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Kill {
    pub arm: String,
    /// Seconds after the measurement window opened.
    pub at_s: f64,
    pub plant_pid: u32,
}

/// One arm's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmFigures {
    pub arm: String,
    pub dir: String,
    pub controller_pid: u32,
    pub plant_pid: u32,
    /// CPU and priority of each daemon (the scenario's real-time table).
    pub placement: String,
    /// Trajectory starts sent (the first one and each loop).
    pub starts: u32,
    /// The controller's state and fault at the end of the window.
    pub final_state: String,
    pub final_fault: String,
    pub plant_killed: bool,
    /// One window, or two (before and after the kill).
    pub windows: Vec<WindowFigures>,
    pub controller_rss_kib: Option<u64>,
    pub plant_rss_kib: Option<u64>,
    /// The controller report's `rt.allocations_in_loop` (after `down`).
    pub allocations_in_loop: Option<u64>,
}

/// `bench-arms.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmsReport {
    pub arms: usize,
    pub period_us: u64,
    pub duration_s: f64,
    pub priority: u8,
    pub host: HostFacts,
    pub kill: Option<Kill>,
    /// Bytes used on /dev/shm: before the arms were up, with them up, at the window's end.
    pub shm_used_before: Option<u64>,
    pub shm_used_up: Option<u64>,
    pub shm_used_end: Option<u64>,
    pub per_arm: Vec<ArmFigures>,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map(|x| format!("{x:.digits$}"))
        .unwrap_or_else(|| "-".to_string())
}

fn mib(b: Option<u64>) -> String {
    b.map(|x| format!("{:.1} MiB", x as f64 / 1_048_576.0))
        .unwrap_or_else(|| "-".to_string())
}

/// The printed table.
pub fn render(r: &ArmsReport, dir: &Path) -> String {
    let mut out = format!(
        "armloop bench --arms {}: {} µs period ({:.0} Hz), {:.0} s window, FIFO {} → {}\n",
        r.arms,
        r.period_us,
        1e6 / r.period_us as f64,
        r.duration_s,
        r.priority,
        dir.display()
    );
    out += &format!(
        "  host: {} × {}, kernel {} ({})\n",
        r.host.cpu_model, r.host.cpus, r.host.kernel_release, r.host.kernel_preempt
    );
    if let Some(k) = &r.kill {
        out += &format!(
            "  killed: {}'s plant (pid {}) with SIGKILL {:.1} s into the window\n",
            k.arm, k.plant_pid, k.at_s
        );
    }
    out += &format!(
        "  {:<12} {:<16} {:>6} {:>7} {:>7} {:>8} {:>6} {:>5} {:>5} {:>7} {:>6} {:>6}\n",
        "arm",
        "window",
        "cycles",
        "wake50",
        "wake99",
        "wakemax",
        "misses",
        "skip",
        "lost",
        "rms mm",
        "ctl %",
        "plant%"
    );
    for a in &r.per_arm {
        for w in &a.windows {
            out += &format!(
                "  {:<12} {:<16} {:>6} {:>7.1} {:>7.1} {:>8.1} {:>6} {:>5} {:>5} {:>7} {:>6} {:>6}\n",
                a.arm,
                w.label,
                w.cycles,
                w.wakeup_us.p50,
                w.wakeup_us.p99,
                w.wakeup_us.max,
                w.deadline_misses,
                w.skipped_releases,
                w.frames_lost
                    .map(|x| x.to_string())
                    .unwrap_or_else(|| "-".to_string()),
                opt(w.tracking_rms_mm, 3),
                opt(w.controller_cpu_pct, 1),
                opt(w.plant_cpu_pct, 1),
            );
        }
    }
    out += "  (wake-up µs; misses: commands later than release + budget; lost: sensor frames the controller lost)\n";
    for a in &r.per_arm {
        out += &format!(
            "  {}: {}; {} start(s); end state {}{}; RSS controller {} KiB, plant {} KiB; loop allocations {}{}\n",
            a.arm,
            a.placement,
            a.starts,
            a.final_state,
            if a.final_fault.is_empty() {
                String::new()
            } else {
                format!(" ({})", a.final_fault)
            },
            a.controller_rss_kib
                .map(|x| x.to_string())
                .unwrap_or_else(|| "-".to_string()),
            a.plant_rss_kib
                .map(|x| x.to_string())
                .unwrap_or_else(|| "-".to_string()),
            a.allocations_in_loop
                .map(|x| x.to_string())
                .unwrap_or_else(|| "-".to_string()),
            if a.plant_killed { "; plant killed" } else { "" },
        );
        let lost: u64 = a.windows.iter().map(|w| w.telemetry_lost).sum();
        if lost > 0 {
            out += &format!(
                "  {}: the bench's own subscriber lost {lost} telemetry frame(s) (not the arm's)\n",
                a.arm
            );
        }
    }
    out += &format!(
        "  /dev/shm used: {} before, {} with the arms up, {} at the end\n",
        mib(r.shm_used_before),
        mib(r.shm_used_up),
        mib(r.shm_used_end)
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::arms_stats::{window, Sample};

    fn arm(name: &str, killed: bool, windows: Vec<WindowFigures>) -> ArmFigures {
        ArmFigures {
            arm: name.to_string(),
            dir: format!("/tmp/{name}"),
            controller_pid: 10,
            plant_pid: 11,
            placement: "controller CPU 1 FIFO 80, plant CPU 0 FIFO 79".to_string(),
            starts: 2,
            final_state: if killed { "faulted" } else { "running" }.to_string(),
            final_fault: if killed { "sensor_stale" } else { "" }.to_string(),
            plant_killed: killed,
            windows,
            controller_rss_kib: Some(9000),
            plant_rss_kib: None,
            allocations_in_loop: Some(0),
        }
    }

    #[test]
    fn the_table_shows_each_arm_and_window_side_by_side() {
        let s: Vec<Sample> = (0..100)
            .map(|k| Sample {
                release_ns: k * 1_000_000,
                wakeup_ns: 20_000 + k * 100,
                published_ns: k * 1_000_000 + 30_000,
                cycle: k,
                sequence: k + 1,
                energized: true,
                error_m: 0.0005,
            })
            .collect();
        let before = window("before the kill", &s, 0, 50_000_000, 500_000);
        let after = window("after the kill", &s, 50_000_000, 100_000_000, 500_000);
        let r = ArmsReport {
            arms: 2,
            period_us: 1000,
            duration_s: 10.0,
            priority: 80,
            host: HostFacts::read(),
            kill: Some(Kill {
                arm: "bench0".to_string(),
                at_s: 5.0,
                plant_pid: 11,
            }),
            shm_used_before: Some(0),
            shm_used_up: Some(2 * 1_048_576),
            shm_used_end: None,
            per_arm: vec![
                arm("bench0", true, vec![before.clone(), after.clone()]),
                arm("bench1", false, vec![before, after]),
            ],
        };
        let t = render(&r, Path::new("/tmp/x"));
        assert_eq!(t.matches("before the kill").count(), 2, "{t}");
        assert_eq!(t.matches("after the kill").count(), 2, "{t}");
        assert!(t.contains("killed: bench0's plant (pid 11)"), "{t}");
        assert!(t.contains("end state faulted (sensor_stale)"), "{t}");
        assert!(t.contains("2.0 MiB with the arms up, - at the end"), "{t}");
        assert!(t.contains("0.500"), "the RMS in mm: {t}");
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(json["per_arm"][1]["windows"][0]["cycles"], 50);
        assert_eq!(json["kill"]["arm"], "bench0");
    }
}
