//! What the monitor knows about one arm, built from the frames it received: the newest
//! telemetry, the tip path and the reference path of the last few seconds, the latency
//! windows, the gap counts, the newest status and the last events. Plain data, no I/O.

use super::gaps::GapCounter;
use super::window::LatencyWindow;
use ipc_types::{EventFrame, ServiceState, StatusFrame, TelemetryFrame};
use std::collections::VecDeque;

/// Seconds of tip path kept for the plot.
pub const PATH_S: f64 = 3.0;
/// One plotted point per this many seconds of the controller's time (the plot has a few
/// hundred cells; 10 ms keeps 300 points).
const PATH_STEP_S: f64 = 0.01;
/// Events kept.
pub const EVENTS_KEPT: usize = 32;

/// The newest status frame, decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusView {
    pub state: String,
    pub fault: String,
    pub law: String,
    pub plant_alive: bool,
    pub uptime_s: f64,
    pub period_us: f64,
    pub cycles: u64,
    pub deadline_misses: u64,
    pub frames_lost: u64,
}

/// One event, decoded.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EventView {
    /// When it happened (CLOCK_MONOTONIC, s).
    pub t_s: f64,
    pub source: String,
    pub kind: String,
    pub reason: String,
    /// When this monitor took it (CLOCK_MONOTONIC of the monitor's host, s): remotely, minus
    /// `t_s` is how late the event arrived (hosts on one machine share the clock; across
    /// machines the two clocks are unrelated).
    pub received_t_s: f64,
}

/// One point of the plotted paths: the controller's time, the tip and its reference (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    pub t_s: f64,
    pub x: [f64; 2],
    pub x_ref: [f64; 2],
}

/// Everything shown for one arm.
#[derive(Debug, Clone)]
pub struct ArmView {
    pub arm: String,
    /// The host that publishes the arm, for an arm seen through a bridge (None: this host).
    pub host: Option<String>,
    pub latest: Option<TelemetryFrame>,
    pub status: Option<StatusView>,
    pub path: VecDeque<PathPoint>,
    pub wakeup: LatencyWindow,
    pub execution: LatencyWindow,
    pub gaps: GapCounter,
    pub events: VecDeque<EventView>,
    /// Malformed status or event frames received (dropped).
    pub malformed: u64,
    /// Release time of the first telemetry frame received (ns).
    pub first_release_ns: Option<u64>,
}

impl ArmView {
    /// An arm of which nothing was received yet.
    pub fn new(arm: &str) -> Self {
        Self {
            arm: arm.to_string(),
            host: None,
            latest: None,
            status: None,
            path: VecDeque::new(),
            wakeup: LatencyWindow::new(),
            execution: LatencyWindow::new(),
            gaps: GapCounter::default(),
            events: VecDeque::new(),
            malformed: 0,
            first_release_ns: None,
        }
    }

    /// Takes one telemetry frame.
    pub fn on_telemetry(&mut self, f: &TelemetryFrame) {
        self.gaps.observe(f.header.sequence, f.cycle);
        self.take(f);
    }

    /// Takes one telemetry frame that came through a bridge, whose sequence gaps are mostly
    /// frames its decimation left out (crate::monitor::gaps).
    pub fn on_remote_telemetry(&mut self, f: &TelemetryFrame) {
        self.gaps.observe_remote(f.header.sequence, f.cycle);
        self.take(f);
    }

    fn take(&mut self, f: &TelemetryFrame) {
        self.wakeup.record(f.release_ns, f.wakeup_latency_ns);
        self.execution.record(f.release_ns, f.execution_ns);
        self.first_release_ns.get_or_insert(f.release_ns);
        // A new controller's time starts again at 0: the old path means nothing then.
        if self.path.back().is_some_and(|p| f.t_s < p.t_s) {
            self.path.clear();
        }
        if self
            .path
            .back()
            .is_none_or(|p| f.t_s - p.t_s >= PATH_STEP_S)
        {
            self.path.push_back(PathPoint {
                t_s: f.t_s,
                x: f.x,
                x_ref: f.x_ref,
            });
        }
        while self.path.front().is_some_and(|p| f.t_s - p.t_s > PATH_S) {
            self.path.pop_front();
        }
        self.latest = Some(*f);
    }

    /// Takes one status frame (a malformed one is counted and dropped).
    pub fn on_status(&mut self, f: &StatusFrame) {
        let Ok(state) = f.validate() else {
            self.malformed += 1;
            return;
        };
        self.status = Some(StatusView {
            state: ServiceState::as_str(state).to_string(),
            fault: f.fault.or_empty().to_string(),
            law: f.law.or_empty().to_string(),
            plant_alive: f.plant_alive == 1,
            uptime_s: f.uptime_ns as f64 * 1e-9,
            period_us: f.period_ns as f64 * 1e-3,
            cycles: f.cycles,
            deadline_misses: f.deadline_misses,
            frames_lost: f.frames_lost,
        });
    }

    /// Takes one event frame (a malformed one is counted and dropped).
    pub fn on_event(&mut self, f: &EventFrame) {
        if f.validate().is_err() {
            self.malformed += 1;
            return;
        }
        self.on_event_view(EventView {
            t_s: f.header.sample_time_ns as f64 * 1e-9,
            source: f.source.or_empty().to_string(),
            kind: f.kind.or_empty().to_string(),
            reason: f.reason.or_empty().to_string(),
            received_t_s: armloop_rt::MonotonicClock::now() as f64 * 1e-9,
        });
    }

    /// Takes one decoded event.
    pub fn on_event_view(&mut self, e: EventView) {
        self.events.push_back(e);
        while self.events.len() > EVENTS_KEPT {
            self.events.pop_front();
        }
    }

    /// `host/arm` for an arm seen through a bridge, else the arm's name.
    pub fn label(&self) -> String {
        match &self.host {
            Some(h) => format!("{h}/{}", self.arm),
            None => self.arm.clone(),
        }
    }

    /// The tip's tracking error now, |x_ref − x| (m).
    pub fn tracking_error_m(&self) -> Option<f64> {
        self.latest
            .map(|f| (f.x_ref[0] - f.x[0]).hypot(f.x_ref[1] - f.x[1]))
    }

    /// The largest tracking error over the plotted path (m).
    pub fn tracking_error_max_m(&self) -> Option<f64> {
        self.path
            .iter()
            .map(|p| (p.x_ref[0] - p.x[0]).hypot(p.x_ref[1] - p.x[1]))
            .reduce(f64::max)
    }

    /// Seconds of telemetry (by release time) received so far.
    pub fn telemetry_span_s(&self) -> f64 {
        match (self.first_release_ns, self.latest) {
            (Some(a), Some(f)) => f.release_ns.saturating_sub(a) as f64 * 1e-9,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ipc_types::Text;

    fn frame(seq: u64, t_s: f64) -> TelemetryFrame {
        let mut f = TelemetryFrame::zeroed();
        f.header.sequence = seq;
        f.cycle = seq - 1;
        f.t_s = t_s;
        f.release_ns = (t_s * 1e9) as u64;
        f.wakeup_latency_ns = 30_000;
        f.execution_ns = 5_000;
        f.x = [0.18, 0.06];
        f.x_ref = [0.183, 0.064];
        f
    }

    #[test]
    fn telemetry_fills_the_path_the_windows_and_the_gap_count() {
        let mut v = ArmView::new("arm0");
        // 5 s at 1 kHz, every 10th frame lost.
        for k in 1..=5000u64 {
            if k % 10 != 0 {
                v.on_telemetry(&frame(k, k as f64 * 1e-3));
            }
        }
        assert_eq!(v.gaps.seen, 4500);
        assert_eq!(v.gaps.missed, 499);
        // The path holds the last PATH_S seconds, one point per ~10 ms.
        let span = v.path.back().unwrap().t_s - v.path.front().unwrap().t_s;
        assert!(span <= PATH_S && span > PATH_S - 0.05, "{span}");
        assert!(v.path.len() <= 301, "{}", v.path.len());
        assert!((v.tracking_error_m().unwrap() - 0.005).abs() < 1e-9);
        assert!((v.wakeup.last_second().p50 - 30.0).abs() < 0.5);
        // From frame 1 (1 ms) to frame 4999 (frame 5000 was lost).
        assert!(
            (v.telemetry_span_s() - 4.998).abs() < 1e-6,
            "{}",
            v.telemetry_span_s()
        );
    }

    #[test]
    fn status_and_events_are_decoded_and_malformed_ones_dropped() {
        let mut v = ArmView::new("arm0");
        let mut s = StatusFrame::zeroed();
        s.header.sequence = 1;
        s.state = ServiceState::Running as u32;
        s.law = Text::new("method1");
        s.period_ns = 1_000_000;
        v.on_status(&s);
        let st = v.status.clone().unwrap();
        assert_eq!((st.state.as_str(), st.law.as_str()), ("running", "method1"));
        assert!((st.period_us - 1000.0).abs() < 1e-9);
        s.state = 77;
        v.on_status(&s);
        assert_eq!(v.malformed, 1);
        assert_eq!(v.status.as_ref().unwrap().state, "running");
        let mut e = EventFrame::zeroed();
        e.header.sequence = 1;
        e.kind = Text::new("operator_stop");
        for _ in 0..(EVENTS_KEPT + 5) {
            v.on_event(&e);
        }
        assert_eq!(v.events.len(), EVENTS_KEPT);
        assert_eq!(v.events.back().unwrap().kind, "operator_stop");
    }
}
