//! The table `armloop bench` prints: host, medians of every figure, ratios against the
//! targets, the controller loop's CPU share, and any run that failed or allocated in its loop.

use super::BenchReport;
use std::path::Path;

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
    out += &match r.sched_rt_runtime_us {
        Some(-1) => "  RT throttling: off (sched_rt_runtime_us -1)\n".to_string(),
        Some(v) => format!(
            "  RT throttling: FIFO threads may run {v} of every 1000000 µs ({:.1} % of a CPU); the sleep_spin run's loop used the share shown per run below\n",
            v as f64 / 1e4
        ),
        None => "  RT throttling: sched_rt_runtime_us unreadable\n".to_string(),
    };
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
    out += "  ratios and targets (median over the runs, spread min..max; each run in brackets):\n";
    for x in &r.ratios {
        let runs: Vec<String> = x.per_run.iter().map(|v| format!("{v:.2}")).collect();
        out += &format!(
            "  {:<46} {:>8.2} {:<2} ({:.2}..{:.2})  target {:<8} {}  [{}]\n",
            x.label,
            x.median,
            x.unit,
            x.min,
            x.max,
            x.target,
            if x.met { "met" } else { "NOT met" },
            runs.join(", ")
        );
    }
    for (k, run) in r.each_run.iter().enumerate() {
        out += &format!(
            "  run {k}: controller loop CPU {:.1} % of a core sleeping, {:.1} % with {}\n",
            100.0 * run.timer.loop_cpu_share,
            100.0 * run.timer_spin.loop_cpu_share,
            run.timer_spin.wake
        );
        let l = &run.load;
        let busy: Vec<String> = l
            .busy_processes
            .iter()
            .take(5)
            .map(|p| format!("{} ({}) {:.0} %", p.name, p.pid, p.cpu_percent))
            .collect();
        out += &format!(
            "  run {k}: load average {:.2} → {:.2}; other busy processes: {}\n",
            l.loadavg_start[0],
            l.loadavg_end[0],
            if busy.is_empty() {
                "none".to_string()
            } else {
                busy.join(", ")
            }
        );
    }
    for (k, run) in r.each_run.iter().enumerate() {
        for a in [
            &run.timer,
            &run.timer_spin,
            &run.sensor,
            &run.sensor_one_core,
        ] {
            if let Some(f) = &a.failure {
                out += &format!("  run {k} {} ({}): FAILED: {f}\n", a.trigger, a.wake);
            }
            if a.allocations_in_loop != 0 {
                out += &format!(
                    "  run {k} {} ({}): {} heap allocations in the loop\n",
                    a.trigger, a.wake, a.allocations_in_loop
                );
            }
        }
    }
    out
}
