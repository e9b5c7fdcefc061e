//! The driver loop's per-tick timing figures leave the loop through a preallocated wait-free
//! ring; a non-real-time thread turns them into per-second interval histograms written into
//! `plant_tick_latency.hlog` and `round_trip.hlog` as each interval closes (rotated as the
//! scenario's `[output]` says), and in service mode rewrites the daemon's report periodically
//! from the same samples and the loop's counters (`crate::live_report`).

use crate::counts::DriverCounts;
use crate::live_report::{snapshot, LiveCounters, LiveReport, LiveStatic};
use armloop_rt::{
    Clock, HlogOutput, IntervalRecorder, LatencyHistogram, MonotonicClock, RotationPolicy, RtError,
    DEFAULT_INTERVAL_NS,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::thread::JoinHandle;

/// Ring capacity in ticks (6.5 s at 10 kHz; drained every few ms).
const RING_TICKS: usize = 1 << 16;

/// The figures the driver writes, in [`TickSample`] order.
pub const DRIVER_FIGURES: [&str; 2] = ["plant_tick_latency", "round_trip"];

/// "No value" in a [`TickSample`] field.
pub const NONE: u64 = u64::MAX;

/// One figure's values at a tick (ns): each tick pushes its latency, and each command received
/// pushes its round trip, with [`NONE`] in the other field.
#[derive(Debug, Clone, Copy)]
pub struct TickSample {
    pub t_ns: u64,
    pub tick_latency_ns: u64,
    pub round_trip_ns: u64,
}

impl TickSample {
    /// A tick's wake-up latency.
    pub fn tick(t_ns: u64, tick_latency_ns: u64) -> Self {
        Self {
            t_ns,
            tick_latency_ns,
            round_trip_ns: NONE,
        }
    }
    /// A received command's round trip.
    pub fn round_trip(t_ns: u64, round_trip_ns: u64) -> Self {
        Self {
            t_ns,
            tick_latency_ns: NONE,
            round_trip_ns,
        }
    }
}

/// What the timing log writes and where.
#[derive(Debug, Clone)]
pub struct TimingLogConfig<'a> {
    /// Run folder (`None`: nothing is recorded or written).
    pub dir: Option<&'a Path>,
    /// Who recorded (each `.hlog` header says it).
    pub comment: String,
    /// Rollover of the `.hlog` files.
    pub rotation: RotationPolicy,
    /// Service mode: the periodic report.
    pub live: Option<LiveReport>,
}

/// The loop's end of the ring.
pub struct TimingSink {
    producer: Option<rtrb::Producer<TickSample>>,
    live: Option<Arc<LiveCounters>>,
    /// Samples that found the ring full.
    pub dropped: u64,
}

impl TimingSink {
    /// Queues one tick without blocking or allocating (a no-op without a run folder).
    pub fn push(&mut self, s: TickSample) {
        if let Some(p) = self.producer.as_mut() {
            if p.push(s).is_err() {
                self.dropped += 1;
            }
        }
    }

    /// Shows the loop's counters to the periodic report (relaxed stores; a no-op without one).
    pub fn store_counts(&self, c: &DriverCounts) {
        if let Some(l) = self.live.as_ref() {
            l.store(c);
        }
    }

    /// True if a periodic report reads the counters (the loop then stores them each tick).
    pub fn wants_counts(&self) -> bool {
        self.live.is_some()
    }
}

/// The writer thread.
pub struct TimingWriter {
    handle: Option<JoinHandle<Result<Vec<PathBuf>, RtError>>>,
    done: Arc<AtomicBool>,
    statics: Option<mpsc::Sender<LiveStatic>>,
}

/// Starts the writer thread (none without a run folder).
pub fn start(cfg: TimingLogConfig<'_>) -> Result<(TimingSink, TimingWriter), RtError> {
    let done = Arc::new(AtomicBool::new(false));
    let Some(dir) = cfg.dir else {
        return Ok((
            TimingSink {
                producer: None,
                live: None,
                dropped: 0,
            },
            TimingWriter {
                handle: None,
                done,
                statics: None,
            },
        ));
    };
    let (producer, mut consumer) = rtrb::RingBuffer::<TickSample>::new(RING_TICKS);
    let output = HlogOutput {
        dir: dir.to_path_buf(),
        comment: cfg.comment,
        rotation: cfg.rotation,
    };
    let mut recorder = IntervalRecorder::new(&DRIVER_FIGURES, DEFAULT_INTERVAL_NS, output)?;
    let counters = cfg.live.as_ref().map(|_| Arc::new(LiveCounters::default()));
    let (statics_tx, statics_rx) = mpsc::channel::<LiveStatic>();
    let mut live = match (cfg.live, counters.as_ref()) {
        (Some(l), Some(c)) => Some(Periodic {
            report: l,
            counters: Arc::clone(c),
            statics: None,
            tick_latency: LatencyHistogram::new()?,
            round_trip: LatencyHistogram::new()?,
            next_ns: 0,
        }),
        _ => None,
    };
    let done_w = Arc::clone(&done);
    let handle = std::thread::Builder::new()
        .name("driver-hlog".to_string())
        .spawn(move || -> Result<Vec<PathBuf>, RtError> {
            loop {
                let finished = done_w.load(Ordering::Acquire);
                while let Ok(s) = consumer.pop() {
                    if s.tick_latency_ns != NONE {
                        recorder.record(0, s.t_ns, s.tick_latency_ns)?;
                    }
                    if s.round_trip_ns != NONE {
                        recorder.record(1, s.t_ns, s.round_trip_ns)?;
                    }
                    if let Some(p) = live.as_mut() {
                        p.add(&s);
                    }
                }
                if finished {
                    break;
                }
                if let Some(p) = live.as_mut() {
                    if let Ok(st) = statics_rx.try_recv() {
                        p.statics = Some(st);
                    }
                    p.maybe_write(MonotonicClock.now_ns());
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            recorder.finish()
        })
        .map_err(|e| RtError::IntervalLog {
            file: "driver-hlog thread".to_string(),
            reason: e.to_string(),
        })?;
    Ok((
        TimingSink {
            producer: Some(producer),
            live: counters,
            dropped: 0,
        },
        TimingWriter {
            handle: Some(handle),
            done,
            statics: Some(statics_tx),
        },
    ))
}

/// The periodic report's state on the writer thread.
struct Periodic {
    report: LiveReport,
    counters: Arc<LiveCounters>,
    statics: Option<LiveStatic>,
    tick_latency: LatencyHistogram,
    round_trip: LatencyHistogram,
    next_ns: u64,
}

impl Periodic {
    fn add(&mut self, s: &TickSample) {
        if s.tick_latency_ns != NONE {
            self.tick_latency.record_ns(s.tick_latency_ns);
        }
        if s.round_trip_ns != NONE {
            self.round_trip.record_ns(s.round_trip_ns);
        }
    }

    /// Writes a report once the interval passed (not before the loop started).
    fn maybe_write(&mut self, now_ns: u64) {
        let Some(st) = self.statics.as_ref() else {
            return;
        };
        if self.next_ns == 0 {
            self.next_ns = now_ns + self.report.every_ns;
            return;
        }
        if now_ns < self.next_ns {
            return;
        }
        self.next_ns = now_ns + self.report.every_ns;
        let r = snapshot(&self.counters, &self.tick_latency, &self.round_trip, st);
        (self.report.write)(&r);
    }
}

impl Drop for TimingWriter {
    fn drop(&mut self) {
        // An early way out of the loop (a hardware error) still lets the thread end.
        self.done.store(true, Ordering::Release);
    }
}

impl TimingWriter {
    /// Hands the periodic report what is known once the loop is set up (no-op without one).
    pub fn begin_live(&self, st: LiveStatic) {
        if let Some(tx) = self.statics.as_ref() {
            let _ = tx.send(st);
        }
    }

    /// Tells the thread that no more ticks come and waits until it wrote the logs.
    pub fn finish(mut self, sink: TimingSink) -> Result<Vec<PathBuf>, RtError> {
        drop(sink);
        self.done.store(true, Ordering::Release);
        match self.handle.take() {
            None => Ok(Vec::new()),
            Some(h) => h.join().unwrap_or_else(|_| {
                Err(RtError::IntervalLog {
                    file: "driver .hlog files".to_string(),
                    reason: "the writer thread panicked".to_string(),
                })
            }),
        }
    }
}
