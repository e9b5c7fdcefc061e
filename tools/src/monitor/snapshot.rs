//! `armloop monitor [ARM] --once --json`: subscribes, collects a second of telemetry per arm,
//! prints one JSON snapshot (fields in README, Live monitor) and exits.

use super::arm_view::{ArmView, EventView};
use super::error::MonitorError;
use super::source::Source;
use super::window::Percentiles;
use serde::Serialize;
use std::time::{Duration, Instant};

/// Telemetry to collect per arm (by the frames' release times).
const COLLECT_S: f64 = 1.0;
/// How long to wait for the first telemetry frame and the status frame (a host stall or a
/// controller still starting; generous).
const FIRST_FRAME_WAIT: Duration = Duration::from_secs(5);
/// The longest the whole collection may take (a stalled controller).
const COLLECT_WAIT: Duration = Duration::from_secs(10);
/// Between two drains: well inside the 256-frame buffer at 10 kHz (25.6 ms).
const POLL: Duration = Duration::from_millis(5);
/// Events in the snapshot.
const EVENTS_SHOWN: usize = 10;

/// Wake-up and execution percentiles over one window (µs).
#[derive(Debug, Serialize)]
pub struct Latency {
    pub window_s: f64,
    pub wakeup_us: Percentiles,
    pub execution_us: Percentiles,
}

/// Telemetry frames this monitor received and missed.
#[derive(Debug, Serialize)]
pub struct TelemetryCount {
    pub seen: u64,
    pub missed: u64,
    pub skipped_releases: u64,
    /// Through a bridge: frames its decimation did not send (absent for this host's arms).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub not_sent: Option<u64>,
}

/// One arm's snapshot.
#[derive(Debug, Serialize)]
pub struct ArmSnapshot {
    pub arm: String,
    /// The publishing host, for an arm seen through a bridge (absent for this host's arms).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub host: Option<String>,
    pub state: Option<String>,
    pub fault: Option<String>,
    pub law: Option<String>,
    pub plant_alive: Option<bool>,
    pub uptime_s: Option<f64>,
    pub period_us: Option<f64>,
    pub cycles: Option<u64>,
    pub deadline_misses: Option<u64>,
    pub frames_lost: Option<u64>,
    pub cycle: u64,
    pub t_s: f64,
    pub q: [f64; 2],
    pub q_ref: [f64; 2],
    pub x: [f64; 2],
    pub x_ref: [f64; 2],
    pub tracking_error_m: f64,
    pub latency: Latency,
    pub telemetry: TelemetryCount,
    pub events: Vec<EventView>,
}

/// The printed document.
#[derive(Debug, Serialize)]
pub struct Snapshot {
    pub arms: Vec<ArmSnapshot>,
}

/// One arm's snapshot from its view (its newest telemetry frame must exist).
pub fn of(view: &mut ArmView) -> Option<ArmSnapshot> {
    let f = view.latest?;
    let st = view.status.clone();
    Some(ArmSnapshot {
        arm: view.arm.clone(),
        host: view.host.clone(),
        state: st.as_ref().map(|s| s.state.clone()),
        fault: st.as_ref().map(|s| s.fault.clone()),
        law: st.as_ref().map(|s| s.law.clone()),
        plant_alive: st.as_ref().map(|s| s.plant_alive),
        uptime_s: st.as_ref().map(|s| s.uptime_s),
        period_us: st.as_ref().map(|s| s.period_us),
        cycles: st.as_ref().map(|s| s.cycles),
        deadline_misses: st.as_ref().map(|s| s.deadline_misses),
        frames_lost: st.as_ref().map(|s| s.frames_lost),
        cycle: f.cycle,
        t_s: f.t_s,
        q: f.q,
        q_ref: f.q_ref,
        x: f.x,
        x_ref: f.x_ref,
        tracking_error_m: view.tracking_error_m().unwrap_or(0.0),
        latency: Latency {
            window_s: view.telemetry_span_s().min(COLLECT_S),
            wakeup_us: view.wakeup.last_second(),
            execution_us: view.execution.last_second(),
        },
        telemetry: TelemetryCount {
            seen: view.gaps.seen,
            missed: view.gaps.missed,
            skipped_releases: view.gaps.skipped,
            not_sent: view.host.is_some().then_some(view.gaps.not_sent),
        },
        events: view
            .events
            .iter()
            .rev()
            .take(EVENTS_SHOWN)
            .rev()
            .cloned()
            .collect(),
    })
}

/// Collects and returns the snapshot of `arm`, or of every live arm, of `source`.
pub fn collect(mut source: Source, arm: Option<&str>) -> Result<Snapshot, MonitorError> {
    let arms = match arm {
        Some(a) => vec![source.require_live(a)?],
        None => source.require_any()?,
    };
    let mut feeds = Vec::new();
    for a in &arms {
        feeds.push((source.open(a)?, source.view(a)));
    }
    if let Source::Zenoh(z) = &source {
        // A script (or a test) that injects something while the snapshot collects learns
        // here that the arms were seen and their events are subscribed.
        eprintln!(
            "armloop monitor: following {} through {}",
            arms.join(", "),
            z.endpoint()
        );
    }
    let start = Instant::now();
    loop {
        source.drain();
        for (f, v) in feeds.iter_mut() {
            f.drain(v);
        }
        let done = feeds
            .iter()
            .all(|(_, v)| v.telemetry_span_s() >= COLLECT_S && v.status.is_some());
        // A batch-mode controller publishes no status: it is reported without one.
        let enough_without_status = start.elapsed() > FIRST_FRAME_WAIT
            && feeds.iter().all(|(_, v)| v.telemetry_span_s() >= COLLECT_S);
        if done || enough_without_status || start.elapsed() > COLLECT_WAIT {
            break;
        }
        if start.elapsed() > FIRST_FRAME_WAIT {
            if let Some((_, v)) = feeds.iter().find(|(_, v)| v.latest.is_none()) {
                return Err(MonitorError::NoTelemetry {
                    arm: v.label(),
                    waited_s: FIRST_FRAME_WAIT.as_secs_f64(),
                });
            }
        }
        std::thread::sleep(POLL);
    }
    let mut out = Vec::new();
    for (_, v) in feeds.iter_mut() {
        match of(v) {
            Some(s) => out.push(s),
            None => {
                return Err(MonitorError::NoTelemetry {
                    arm: v.label(),
                    waited_s: COLLECT_WAIT.as_secs_f64(),
                })
            }
        }
    }
    Ok(Snapshot { arms: out })
}

/// `--once --json`: prints the snapshot; exit 1 with one line on stderr if it cannot.
pub fn command(source: Source, arm: Option<&str>) -> std::process::ExitCode {
    let text =
        collect(source, arm).and_then(|s| serde_json::to_string_pretty(&s).map_err(Into::into));
    match text {
        Ok(text) => {
            println!("{text}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("armloop monitor: {e}");
            std::process::ExitCode::from(1)
        }
    }
}
