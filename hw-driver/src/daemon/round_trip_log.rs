//! `bus_round_trip.hlog`: the per-cycle bus round trips leave the backend through a wait-free
//! ring (pushed on the real-time thread, see `counters.rs`); this non-real-time thread turns
//! them into per-second interval histograms with the same `.hlog` writer as the other figures
//! and writes the file into the run folder when the run ends.

use armloop_rt::{HlogOutput, IntervalRecorder, RotationPolicy, RtError, DEFAULT_INTERVAL_NS};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

/// The figure's name (the file is `<name>.hlog`).
pub const FIGURE: &str = "bus_round_trip";

/// Ring capacity in cycles (65 s at 1 kHz; drained every few ms).
const RING: usize = 1 << 16;

/// The writer thread.
pub struct RoundTripLog {
    handle: Option<JoinHandle<Result<Vec<PathBuf>, RtError>>>,
    done: Arc<AtomicBool>,
}

/// Starts the writer for `dir`; returns the ring's producer for the backend.
pub fn start(
    dir: &Path,
    comment: String,
    rotation: RotationPolicy,
) -> Result<(rtrb::Producer<(u64, u64)>, RoundTripLog), RtError> {
    let (producer, mut consumer) = rtrb::RingBuffer::<(u64, u64)>::new(RING);
    let output = HlogOutput {
        dir: dir.to_path_buf(),
        comment,
        rotation,
    };
    let mut recorder = IntervalRecorder::new(&[FIGURE], DEFAULT_INTERVAL_NS, output)?;
    let done = Arc::new(AtomicBool::new(false));
    let done_w = Arc::clone(&done);
    let handle = std::thread::Builder::new()
        .name("bus-hlog".to_string())
        .spawn(move || -> Result<Vec<PathBuf>, RtError> {
            loop {
                let finished = done_w.load(Ordering::Acquire);
                while let Ok((t_ns, rt_ns)) = consumer.pop() {
                    recorder.record(0, t_ns, rt_ns)?;
                }
                if finished {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            recorder.finish()
        })
        .map_err(|e| RtError::IntervalLog {
            file: "bus-hlog thread".to_string(),
            reason: e.to_string(),
        })?;
    Ok((
        producer,
        RoundTripLog {
            handle: Some(handle),
            done,
        },
    ))
}

impl RoundTripLog {
    /// No more cycles come: drain the ring, write the file, wait for it.
    pub fn finish(mut self) -> Result<Vec<PathBuf>, RtError> {
        self.done.store(true, Ordering::Release);
        match self.handle.take() {
            None => Ok(Vec::new()),
            Some(h) => h.join().unwrap_or_else(|_| {
                Err(RtError::IntervalLog {
                    file: "bus_round_trip.hlog".to_string(),
                    reason: "the writer thread panicked".to_string(),
                })
            }),
        }
    }
}

impl Drop for RoundTripLog {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Release);
    }
}
