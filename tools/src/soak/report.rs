//! `soak-report.json` and `soak-report.md`: what a soak measured (windows, resource samples,
//! losses with their causes, faults with their judgement, the daemons' own end-of-run
//! figures) and its verdicts, and the few lines printed at its end.

use super::judge::{ExplainedLoss, FaultSeen, Sample, Verdict};
use super::track::{SeenEvent, Stall, WindowSummary};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// What the daemons' own reports (written at `armloop down`) say.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DaemonFigures {
    pub controller_report: bool,
    pub plant_report: bool,
    pub cycles: Option<u64>,
    pub controller_allocations_in_loop: Option<u64>,
    pub plant_allocations_in_loop: Option<u64>,
    pub controller_skipped_releases: Option<u64>,
    pub plant_skipped_releases: Option<u64>,
    pub deadline_misses: Option<u64>,
    pub sensor_frames_lost: Option<u64>,
    pub command_frames_lost: Option<u64>,
    pub telemetry_dropped: Option<u64>,
    pub controller_wakeup_max_us: Option<f64>,
    pub plant_tick_max_us: Option<f64>,
}

/// The whole report.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SoakReport {
    pub arm: String,
    pub scenario: String,
    /// What each `start` asked for.
    pub trajectory: String,
    pub run_dir: String,
    pub duration_s: f64,
    pub ran_s: f64,
    pub window_s: f64,
    pub sample_s: f64,
    pub settle_s: f64,
    pub disk_limit_bytes: u64,
    /// Where the wake-up percentiles come from.
    pub wakeup_source: String,
    /// `start` requests the soak sent (the trajectory looped).
    pub starts: u64,
    pub telemetry_frames: u64,
    pub soak_missed_frames: u64,
    pub status_frames: u64,
    pub sensor_frames_seen: u64,
    /// Stalls and events the soak did not keep (its lists were full).
    pub dropped: u64,
    pub daemons: DaemonFigures,
    pub windows: Vec<WindowSummary>,
    pub samples: Vec<Sample>,
    pub losses: Vec<ExplainedLoss>,
    pub faults: Vec<FaultSeen>,
    pub stalls: Vec<Stall>,
    pub events: Vec<SeenEvent>,
    /// The soak's own log: every start, fault, re-arm and why.
    pub log: Vec<String>,
    pub ended_early: Option<String>,
    pub verdicts: Vec<Verdict>,
    pub pass: bool,
}

fn mib(b: u64) -> String {
    format!("{:.2}", b as f64 / 1048576.0)
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or("—".to_string(), |v| v.to_string())
}

/// The readable report.
pub fn markdown(r: &SoakReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Soak of {} ({} s of {} s asked)\n\nScenario `{}`, trajectory `{}` started {} times, run folder `{}`.\n\n**{}**\n",
        r.arm,
        r.ran_s.round(),
        r.duration_s.round(),
        r.scenario,
        r.trajectory,
        r.starts,
        r.run_dir,
        if r.pass { "PASS" } else { "FAIL" }
    );
    let _ = writeln!(s, "## Verdicts\n\n| verdict | | detail |\n|---|---|---|");
    for v in &r.verdicts {
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            v.name,
            if v.pass { "pass" } else { "FAIL" },
            v.detail
        );
    }
    let _ = writeln!(
        s,
        "\n## Windows ({} s)\n\nWake-up latency of the controller (µs), {}. Deadline misses are the status frames' count (late commands and skipped releases); skipped releases of the controller from the jumps of the telemetry's cycle index, of the plant estimated from its sensor frames' sample times; frames lost by the loops, each explained below; soak missed: telemetry frames the soak itself did not receive.\n\n| window | cycles | p50 | p99 | p99.9 | max | deadline misses | skipped (ctl / plant) | frames lost (sensor / command) | soak missed | stalls (max ms) |\n|---|---|---|---|---|---|---|---|---|---|---|",
        r.window_s, r.wakeup_source
    );
    for w in &r.windows {
        let _ = writeln!(
            s,
            "| {:.0}–{:.0} s | {} | {:.0} | {:.0} | {:.0} | {:.0} | {} | {} / {} | {} / {} | {} | {} ({:.1}) |",
            w.start_s,
            w.end_s,
            w.cycles,
            w.wakeup_us.p50,
            w.wakeup_us.p99,
            w.wakeup_us.p999,
            w.wakeup_us.max,
            w.deadline_misses,
            w.controller_skipped,
            w.plant_skipped,
            w.sensor_frames_lost,
            w.command_frames_lost,
            w.soak_missed,
            w.stalls,
            w.max_stall_us / 1e3
        );
    }
    let d = &r.daemons;
    let _ = writeln!(
        s,
        "\n## The daemons' own reports (at `armloop down`)\n\nOver each daemon's whole life, its start-up before the soak subscribed included; deadline misses here are late commands only.\n\n| figure | value |\n|---|---|\n| cycles | {} |\n| heap allocations in the controller loop | {} |\n| heap allocations in the plant loop | {} |\n| skipped releases (controller / plant) | {} / {} |\n| deadline misses | {} |\n| frames lost (sensor / command) | {} / {} |\n| telemetry dropped (controller's writer ring) | {} |\n| wake-up max (controller / plant tick), µs | {} / {} |",
        opt(d.cycles),
        opt(d.controller_allocations_in_loop),
        opt(d.plant_allocations_in_loop),
        opt(d.controller_skipped_releases),
        opt(d.plant_skipped_releases),
        opt(d.deadline_misses),
        opt(d.sensor_frames_lost),
        opt(d.command_frames_lost),
        opt(d.telemetry_dropped),
        opt(d.controller_wakeup_max_us.map(|v| format!("{v:.0}"))),
        opt(d.plant_tick_max_us.map(|v| format!("{v:.0}"))),
    );
    let _ = writeln!(
        s,
        "\n## RSS, shared memory and disk over time (MiB; every {} s, at most 40 rows shown)\n\n| t (s) | controller RSS (anon) | plant RSS (anon) | /dev/shm (files) | run folder |\n|---|---|---|---|---|",
        r.sample_s
    );
    let step = r.samples.len().div_ceil(40).max(1);
    let last = r.samples.len().saturating_sub(1);
    for (i, x) in r.samples.iter().enumerate() {
        if i % step == 0 || i == last {
            let _ = writeln!(
                s,
                "| {:.0} | {} ({}) | {} ({}) | {} ({}) | {} |",
                x.t_s,
                opt(x.controller_rss.map(mib)),
                opt(x.controller_rss_anon.map(mib)),
                opt(x.plant_rss.map(mib)),
                opt(x.plant_rss_anon.map(mib)),
                mib(x.shm_bytes),
                x.shm_files,
                mib(x.disk_bytes)
            );
        }
    }
    let _ = writeln!(s, "\n## Latched faults\n");
    if r.faults.is_empty() {
        let _ = writeln!(s, "None.");
    }
    for f in &r.faults {
        let _ = writeln!(
            s,
            "* {:.1} s `{}` ({}): {}; {}",
            f.t_s,
            f.fault,
            f.reason,
            f.cause,
            if f.rearmed {
                "re-armed"
            } else if f.host_stall.is_some() {
                "not re-armed"
            } else {
                "the soak ended on it"
            }
        );
    }
    let _ = writeln!(s, "\n## Frames lost, each with its cause\n");
    if r.losses.is_empty() {
        let _ = writeln!(s, "None.");
    }
    for l in &r.losses {
        let _ = writeln!(
            s,
            "* {:.1} s: {} {:?} frames: {}",
            l.loss.t_s,
            l.loss.frames,
            l.loss.channel,
            l.cause.as_deref().unwrap_or("UNEXPLAINED")
        );
    }
    let _ = writeln!(s, "\n## The soak's log\n");
    for line in &r.log {
        let _ = writeln!(s, "* {line}");
    }
    s
}

/// The lines printed at the end.
pub fn summary(r: &SoakReport, dir: &str) -> String {
    let mut s = format!(
        "soak of {}: {:.0} s, {} starts, {} cycles, {} faults ({} re-armed), {} frames lost ({} unexplained), soak missed {} telemetry frames\n",
        r.arm,
        r.ran_s,
        r.starts,
        opt(r.daemons.cycles),
        r.faults.len(),
        r.faults.iter().filter(|f| f.rearmed).count(),
        r.losses.iter().map(|l| l.loss.frames).sum::<u64>(),
        r.losses.iter().filter(|l| l.cause.is_none()).count(),
        r.soak_missed_frames
    );
    for w in &r.windows {
        let _ = writeln!(
            s,
            "  {:>6.0}–{:<6.0} s  wake-up p99 {:.0} µs  p99.9 {:.0} µs  max {:.0} µs  misses {}",
            w.start_s,
            w.end_s,
            w.wakeup_us.p99,
            w.wakeup_us.p999,
            w.wakeup_us.max,
            w.deadline_misses
        );
    }
    for v in &r.verdicts {
        let _ = writeln!(
            s,
            "  {} {}: {}",
            if v.pass { "pass" } else { "FAIL" },
            v.name,
            v.detail
        );
    }
    let _ = writeln!(s, "report: {dir}/soak-report.md and {dir}/soak-report.json");
    s
}
