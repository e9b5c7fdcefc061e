//! What the soak saw on the arm's channels, bucketed into windows: the controller's wake-ups,
//! skipped releases and the telemetry frames the soak itself missed (`hil/<arm>/telemetry`),
//! the plant's stalls (gaps in its sensor frames' sample times, `hil/<arm>/sensor`), deadline
//! misses and frames lost (`hil/<arm>/status`, and the plant's command-loss counter in its
//! sensor frames), and every event (`hil/<arm>/events`). Plain data fed by plain values, so
//! the math is tested without daemons (the subscriber thread is `super::watch`).

use armloop_rt::{LatencyHistogram, Percentiles};
use ipc_types::ServiceState;
use serde::{Deserialize, Serialize};

/// Which daemon a stall stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Controller,
    Plant,
}

/// One stretch in which a daemon did not run its loop: from `t_s` (soak time) for
/// `length_us`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stall {
    pub t_s: f64,
    pub side: Side,
    pub length_us: f64,
}

impl Stall {
    /// When the daemon ran again (s).
    pub fn end_s(&self) -> f64 {
        self.t_s + self.length_us / 1e6
    }

    /// True if the stall overlaps `[from_s, to_s]`.
    pub fn overlaps(&self, from_s: f64, to_s: f64) -> bool {
        self.t_s <= to_s && self.end_s() >= from_s
    }
}

/// The channel whose receiver found a gap in the sequence numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Sensor frames the controller never received (its `frames_lost`).
    Sensor,
    /// Command frames the plant never received (its `command_frames_lost`).
    Command,
}

impl Channel {
    /// The daemon that receives on this channel (whose stall overflows its buffer).
    pub fn receiver(self) -> Side {
        match self {
            Self::Sensor => Side::Controller,
            Self::Command => Side::Plant,
        }
    }

    /// The receiver's subscriber buffer (frames): a stall longer than this many periods
    /// overwrites frames it has not read (ipc-types' channel configuration).
    pub fn buffer_frames(self) -> u64 {
        use ipc_types::Frame;
        match self {
            Self::Sensor => ipc_types::SensorFrame::BUFFER as u64,
            Self::Command => ipc_types::CommandFrame::BUFFER as u64,
        }
    }
}

/// Frames lost on one channel, first seen at `t_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Loss {
    pub t_s: f64,
    pub channel: Channel,
    pub frames: u64,
}

/// One event of `hil/<arm>/events`, at `t_s` (soak time, from the event's own timestamp).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeenEvent {
    pub t_s: f64,
    pub source: String,
    pub kind: String,
    pub reason: String,
}

/// The newest status frame, decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    pub t_s: f64,
    pub state: ServiceState,
    pub fault: String,
    pub plant_alive: bool,
    pub cycles: u64,
    pub deadline_misses: u64,
    pub frames_lost: u64,
}

/// One window's counters while it fills.
#[derive(Debug, Clone)]
pub struct Window {
    pub index: usize,
    wakeup: LatencyHistogram,
    pub cycles: u64,
    pub telemetry_frames: u64,
    pub soak_missed: u64,
    pub controller_skipped: u64,
    pub plant_skipped: u64,
    pub deadline_misses: u64,
    pub sensor_frames_lost: u64,
    pub command_frames_lost: u64,
    pub stalls: u64,
    pub max_stall_us: f64,
}

/// One window as the report shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowSummary {
    pub index: usize,
    pub start_s: f64,
    pub end_s: f64,
    /// Controller cycles run (its status frames' counter).
    pub cycles: u64,
    /// Telemetry frames the soak received; the wake-up percentiles are of these.
    pub telemetry_frames: u64,
    /// Telemetry frames the soak itself missed (gaps in their sequence): not the loop's loss.
    pub soak_missed: u64,
    /// Controller wake-up latency of the received frames (µs).
    pub wakeup_us: Percentiles,
    pub deadline_misses: u64,
    pub controller_skipped: u64,
    /// The plant's skipped releases, estimated from its sensor frames' sample times.
    pub plant_skipped: u64,
    pub sensor_frames_lost: u64,
    pub command_frames_lost: u64,
    /// Stalls of either daemon recorded in this window, and the longest (µs).
    pub stalls: u64,
    pub max_stall_us: f64,
}

/// The soak's view of the arm.
#[derive(Debug)]
pub struct Tracker {
    t0_ns: u64,
    window_ns: u64,
    period_ns: u64,
    /// A gap of at least this much beyond the schedule is recorded as a stall (ns).
    stall_record_ns: u64,
    /// An empty histogram each new window starts from (made once: creation can fail).
    empty: LatencyHistogram,
    pub windows: Vec<Window>,
    last_telemetry: Option<(u64, u64)>,
    last_sensor: Option<(u64, u64, u64)>,
    last_status: Option<Status>,
    pub stalls: Vec<Stall>,
    pub losses: Vec<Loss>,
    pub events: Vec<SeenEvent>,
    /// Stalls and events not kept because their lists were full (memory stays bounded).
    pub dropped: u64,
    pub status_frames: u64,
    pub sensor_frames: u64,
}

/// Stalls of at least this long are kept (ns). ASSUMPTION: 5 ms, the upper end of this
/// host's every-few-hundred-ms preemptions (MACHINE-NOTES.md), so the list stays short while
/// a stall that was too short to count as a host stall still shows beside the fault after it
/// (seen under stress-ng: a 13 ms plant stall, then `limit_exceeded` on the speed estimate).
pub const STALL_RECORD_NS: u64 = 5_000_000;

/// At most this many stalls and events are kept (ASSUMPTION: an hour at this host's rate of
/// >16 ms stalls, a few per minute, is well below).
pub const MAX_KEPT: usize = 100_000;

impl Tracker {
    /// Windows of `window_ns` from `t0_ns` (CLOCK_MONOTONIC) for a loop of period `period_ns`.
    pub fn new(t0_ns: u64, window_ns: u64, period_ns: u64) -> Result<Self, armloop_rt::RtError> {
        // The shortest stall that can lose frames (the command buffer's span), capped at
        // STALL_RECORD_NS: every stall that could explain a loss or a fault is kept, and the
        // shorter ones that show next to a fault they do not explain.
        let command_span = Channel::Command.buffer_frames() * period_ns;
        let host = STALL_RECORD_NS;
        Ok(Self {
            t0_ns,
            window_ns: window_ns.max(1),
            period_ns: period_ns.max(1),
            stall_record_ns: command_span.min(host),
            empty: LatencyHistogram::new()?,
            windows: Vec::new(),
            last_telemetry: None,
            last_sensor: None,
            last_status: None,
            stalls: Vec::new(),
            losses: Vec::new(),
            events: Vec::new(),
            dropped: 0,
            status_frames: 0,
            sensor_frames: 0,
        })
    }

    /// Soak time (s) of a CLOCK_MONOTONIC instant.
    pub fn t_s(&self, ns: u64) -> f64 {
        ns.saturating_sub(self.t0_ns) as f64 / 1e9
    }

    fn window(&mut self, ns: u64) -> &mut Window {
        let index = (ns.saturating_sub(self.t0_ns) / self.window_ns) as usize;
        while self.windows.len() <= index {
            let i = self.windows.len();
            self.windows.push(Window::new(i, self.empty.clone()));
        }
        &mut self.windows[index]
    }

    /// A stall of `length_ns` that ended at `ns` (seen in the first frame after it).
    fn stall(&mut self, ns: u64, side: Side, length_ns: u64) {
        let t_s = self.t_s(ns) - length_ns as f64 / 1e9;
        let w = self.window(ns);
        w.stalls += 1;
        w.max_stall_us = w.max_stall_us.max(length_ns as f64 / 1e3);
        if self.stalls.len() < MAX_KEPT {
            self.stalls.push(Stall {
                t_s,
                side,
                length_us: length_ns as f64 / 1e3,
            });
        } else {
            self.dropped += 1;
        }
    }

    /// One telemetry frame: its sequence number (one per controller cycle), cycle index
    /// (release k; it jumps over skipped releases), release time and wake-up latency (ns).
    pub fn on_telemetry(&mut self, sequence: u64, cycle: u64, release_ns: u64, wakeup_ns: u64) {
        let period = self.period_ns;
        let mut stall_ns = wakeup_ns;
        let (mut missed, mut skipped) = (0, 0);
        if let Some((seq0, cycle0)) = self.last_telemetry {
            if sequence > seq0 && cycle > cycle0 {
                let dseq = sequence - seq0;
                missed = dseq - 1;
                skipped = (cycle - cycle0).saturating_sub(dseq);
                // A stall in the sleep wakes late (this frame's latency); one in the cycle
                // makes the next release skip the ones that passed.
                stall_ns = stall_ns.max(skipped * period);
            }
        }
        self.last_telemetry = Some((sequence, cycle));
        let record = self.stall_record_ns;
        let w = self.window(release_ns);
        w.telemetry_frames += 1;
        w.soak_missed += missed;
        w.controller_skipped += skipped;
        w.wakeup.record_ns(wakeup_ns);
        if stall_ns >= record {
            self.stall(release_ns, Side::Controller, stall_ns);
        }
    }

    /// One sensor frame: its sequence number, sample time (ns) and the plant's cumulative
    /// count of command frames lost.
    pub fn on_sensor(&mut self, sequence: u64, sample_ns: u64, command_frames_lost: u64) {
        self.sensor_frames += 1;
        let period = self.period_ns;
        if let Some((seq0, sample0, lost0)) = self.last_sensor {
            if sequence > seq0 && sample_ns > sample0 {
                // The plant samples once per period: time beyond dseq periods is time its loop
                // did not run (its skipped releases), whether or not the soak saw every frame.
                let extra = (sample_ns - sample0).saturating_sub((sequence - seq0) * period);
                if extra >= period {
                    self.window(sample_ns).plant_skipped += extra / period;
                }
                if extra >= self.stall_record_ns {
                    self.stall(sample_ns, Side::Plant, extra);
                }
                if command_frames_lost > lost0 {
                    self.loss(sample_ns, Channel::Command, command_frames_lost - lost0);
                }
            }
        }
        self.last_sensor = Some((sequence, sample_ns, command_frames_lost));
    }

    fn loss(&mut self, ns: u64, channel: Channel, frames: u64) {
        let t_s = self.t_s(ns);
        let w = self.window(ns);
        match channel {
            Channel::Sensor => w.sensor_frames_lost += frames,
            Channel::Command => w.command_frames_lost += frames,
        }
        self.losses.push(Loss {
            t_s,
            channel,
            frames,
        });
    }

    /// One status frame received at `now_ns`; its counters are cumulative since the
    /// controller started, so the window gets the increase since the previous frame.
    pub fn on_status(&mut self, now_ns: u64, status: Status) {
        self.status_frames += 1;
        let (c0, m0, l0) = self
            .last_status
            .as_ref()
            .map_or((0, 0, 0), |s| (s.cycles, s.deadline_misses, s.frames_lost));
        let w = self.window(now_ns);
        w.cycles += status.cycles.saturating_sub(c0);
        w.deadline_misses += status.deadline_misses.saturating_sub(m0);
        if status.frames_lost > l0 {
            self.loss(now_ns, Channel::Sensor, status.frames_lost - l0);
        }
        self.last_status = Some(status);
    }

    /// Soak time (s) of the newest sensor frame's sample, if any arrived.
    pub fn last_sensor_s(&self) -> Option<f64> {
        self.last_sensor.map(|(_, ns, _)| self.t_s(ns))
    }

    /// The newest status, if any arrived.
    pub fn status(&self) -> Option<&Status> {
        self.last_status.as_ref()
    }

    /// One event at `ns` (its own timestamp).
    pub fn on_event(&mut self, ns: u64, source: &str, kind: &str, reason: &str) {
        if self.events.len() >= MAX_KEPT {
            self.dropped += 1;
            return;
        }
        let t_s = self.t_s(ns);
        self.events.push(SeenEvent {
            t_s,
            source: source.to_string(),
            kind: kind.to_string(),
            reason: reason.to_string(),
        });
    }

    /// Every window that starts before `end_ns` (the last one cut there; frames after it are
    /// counted in it, frames in windows after it are left out), as the report shows them.
    pub fn summaries(&self, end_ns: u64) -> Vec<WindowSummary> {
        let end_s = self.t_s(end_ns);
        let len = self.window_ns as f64 / 1e9;
        let count = (end_ns.saturating_sub(self.t0_ns)).div_ceil(self.window_ns) as usize;
        (0..count)
            .map(|i| {
                let start_s = i as f64 * len;
                match self.windows.get(i) {
                    Some(w) => w.summary(start_s, (start_s + len).min(end_s)),
                    None => Window::new(i, self.empty.clone())
                        .summary(start_s, (start_s + len).min(end_s)),
                }
            })
            .collect()
    }
}

impl Window {
    fn new(index: usize, wakeup: LatencyHistogram) -> Self {
        Self {
            index,
            wakeup,
            cycles: 0,
            telemetry_frames: 0,
            soak_missed: 0,
            controller_skipped: 0,
            plant_skipped: 0,
            deadline_misses: 0,
            sensor_frames_lost: 0,
            command_frames_lost: 0,
            stalls: 0,
            max_stall_us: 0.0,
        }
    }

    fn summary(&self, start_s: f64, end_s: f64) -> WindowSummary {
        WindowSummary {
            index: self.index,
            start_s,
            end_s,
            cycles: self.cycles,
            telemetry_frames: self.telemetry_frames,
            soak_missed: self.soak_missed,
            wakeup_us: self.wakeup.percentiles_us(),
            deadline_misses: self.deadline_misses,
            controller_skipped: self.controller_skipped,
            plant_skipped: self.plant_skipped,
            sensor_frames_lost: self.sensor_frames_lost,
            command_frames_lost: self.command_frames_lost,
            stalls: self.stalls,
            max_stall_us: self.max_stall_us,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn tracker() -> Tracker {
        // Windows of 10 s, 1 kHz, starting at 1 s of CLOCK_MONOTONIC.
        Tracker::new(1_000 * MS, 10_000 * MS, MS).expect("histogram")
    }

    #[test]
    fn telemetry_counts_soak_misses_apart_from_skipped_releases() {
        let mut t = tracker();
        let t0 = 1_000 * MS;
        t.on_telemetry(1, 0, t0, 20_000);
        t.on_telemetry(2, 1, t0 + MS, 30_000);
        // The soak missed sequences 3 and 4 (the loop ran them: cycles 2, 3).
        t.on_telemetry(5, 4, t0 + 4 * MS, 25_000);
        // The controller skipped 30 releases (cycle jumps 31, sequence 1): a 30 ms stall.
        t.on_telemetry(6, 35, t0 + 35 * MS, 40_000);
        let w = &t.windows[0];
        assert_eq!(w.telemetry_frames, 4);
        assert_eq!(w.soak_missed, 2);
        assert_eq!(w.controller_skipped, 30);
        assert_eq!(t.stalls.len(), 1);
        assert_eq!(t.stalls[0].side, Side::Controller);
        assert!((t.stalls[0].length_us - 30_000.0).abs() < 1.0);
        // It began 30 ms before the frame that showed it.
        assert!(
            (t.stalls[0].t_s - 0.005).abs() < 1e-9,
            "{}",
            t.stalls[0].t_s
        );
        let s = &t.summaries(t0 + 10_000 * MS)[0];
        assert_eq!(s.wakeup_us.count, 4);
        assert!((s.wakeup_us.max - 40.0).abs() < 0.1, "{}", s.wakeup_us.max);
    }

    #[test]
    fn a_late_wake_up_alone_is_a_stall() {
        let mut t = tracker();
        let t0 = 1_000 * MS;
        t.on_telemetry(1, 0, t0, 20_000);
        t.on_telemetry(2, 1, t0 + MS, 25 * MS);
        assert_eq!(t.stalls.len(), 1);
        assert!((t.stalls[0].length_us - 25_000.0).abs() < 1.0);
    }

    #[test]
    fn plant_gaps_are_its_skipped_releases_even_when_the_soak_missed_frames() {
        let mut t = tracker();
        let t0 = 1_000 * MS;
        t.on_sensor(1, t0, 0);
        // The soak missed 9 frames (sequence +10, 10 ms): no stall.
        t.on_sensor(11, t0 + 10 * MS, 0);
        // 2 frames later but 42 ms on: the plant did not run for 40 ms.
        t.on_sensor(13, t0 + 52 * MS, 3);
        assert_eq!(t.windows[0].plant_skipped, 40);
        assert_eq!(t.stalls.len(), 1);
        assert_eq!(t.stalls[0].side, Side::Plant);
        assert!((t.stalls[0].end_s() - 0.052).abs() < 1e-9);
        assert_eq!(t.last_sensor_s(), Some(0.052));
        assert_eq!(
            t.losses,
            vec![Loss {
                t_s: 0.052,
                channel: Channel::Command,
                frames: 3
            }]
        );
    }

    #[test]
    fn status_counters_are_split_into_windows_by_their_increase() {
        let mut t = tracker();
        let t0 = 1_000 * MS;
        let status = |cycles, misses, lost| Status {
            t_s: 0.0,
            state: ServiceState::Running,
            fault: String::new(),
            plant_alive: true,
            cycles,
            deadline_misses: misses,
            frames_lost: lost,
        };
        t.on_status(t0 + 100 * MS, status(100, 1, 0));
        t.on_status(t0 + 9_000 * MS, status(9_000, 3, 0));
        t.on_status(t0 + 11_000 * MS, status(11_000, 4, 7));
        let s = t.summaries(t0 + 15_000 * MS);
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].cycles, s[0].deadline_misses), (9_000, 3));
        assert_eq!((s[1].cycles, s[1].deadline_misses), (2_000, 1));
        assert_eq!(s[1].sensor_frames_lost, 7);
        assert_eq!(s[1].end_s, 15.0);
        assert_eq!(t.losses.len(), 1);
        assert_eq!(t.losses[0].channel, Channel::Sensor);
    }

    #[test]
    fn windows_without_data_still_show() {
        let t = tracker();
        let s = t.summaries(1_000 * MS + 25_000 * MS);
        assert_eq!(s.len(), 3);
        assert_eq!(t.summaries(1_000 * MS + 20_000 * MS).len(), 2);
        assert_eq!(s[2].start_s, 20.0);
        assert_eq!(s[2].end_s, 25.0);
    }
}
