//! The driver loop's per-tick timing figures leave the loop through a preallocated wait-free
//! ring; a non-real-time thread turns them into per-second interval histograms and writes
//! `plant_tick_latency.hlog` and `round_trip.hlog` into the run folder when the loop ends.

use armloop_rt::{IntervalRecorder, RtError, DEFAULT_INTERVAL_NS};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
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

/// The loop's end of the ring.
pub struct TimingSink {
    producer: Option<rtrb::Producer<TickSample>>,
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
}

/// The writer thread.
pub struct TimingWriter {
    handle: Option<JoinHandle<Result<Vec<PathBuf>, RtError>>>,
    done: Arc<AtomicBool>,
}

/// Starts the writer thread for `dir` (`None`: nothing is recorded or written).
pub fn start(dir: Option<&Path>, comment: String) -> Result<(TimingSink, TimingWriter), RtError> {
    let done = Arc::new(AtomicBool::new(false));
    let Some(dir) = dir else {
        return Ok((
            TimingSink {
                producer: None,
                dropped: 0,
            },
            TimingWriter { handle: None, done },
        ));
    };
    let (producer, mut consumer) = rtrb::RingBuffer::<TickSample>::new(RING_TICKS);
    let mut recorder = IntervalRecorder::new(&DRIVER_FIGURES, DEFAULT_INTERVAL_NS)?;
    let dir = dir.to_path_buf();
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
                }
                if finished {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            recorder.write_all(&dir, &comment)
        })
        .map_err(|e| RtError::IntervalLog {
            file: "driver-hlog thread".to_string(),
            reason: e.to_string(),
        })?;
    Ok((
        TimingSink {
            producer: Some(producer),
            dropped: 0,
        },
        TimingWriter {
            handle: Some(handle),
            done,
        },
    ))
}

impl Drop for TimingWriter {
    fn drop(&mut self) {
        // An early way out of the loop (a hardware error) still lets the thread end.
        self.done.store(true, Ordering::Release);
    }
}

impl TimingWriter {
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
