//! Telemetry leaves the real-time loop through a preallocated wait-free SPSC ring; a
//! non-real-time writer thread drains it into `telemetry.csv`, the tracking statistics, and the
//! controller's `.hlog` interval logs (one per timing figure, see [`HLOG_FIGURES`]), both written
//! as they come and rotated as the scenario's `[output]` says (`armloop_rt::rotation`). In
//! service mode the same thread rewrites `controller-report.json` periodically from the frames
//! it drains (`crate::live_report`): the loop itself never writes, locks or allocates for it.

use crate::live_report::{LiveReport, LiveStatic};
use crate::tracking::{TrackingStats, TrackingSummary};
use armloop_rt::{
    Clock, HlogOutput, MonotonicClock, RotatingFile, RotationPolicy, DEFAULT_INTERVAL_NS,
};
use ipc_types::TelemetryFrame;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::thread::JoinHandle;

/// Ring capacity in frames: 65 s at 1 kHz, 6.5 s at 10 kHz, drained every few ms.
pub const RING_FRAMES: usize = 1 << 16;

/// The columns of `telemetry.csv`, one row per controller cycle.
pub const CSV_HEADER: &str = "t_s,cycle,q1,q2,dq1,dq2,q1_ref,q2_ref,x,y,x_ref,y_ref,tau1,tau2,wakeup_latency_us,execution_us,sensor_to_command_us,round_trip_us,sensor_seq,sensor_status,command_flags";

/// The telemetry file's name (the newest of its set when it rotates).
pub const CSV_FILE: &str = "telemetry.csv";

/// The controller's interval logs, one `<name>.hlog` each: wake-up latency, execution time and
/// sensor-to-command latency (the latter once per new sensor frame, as the histograms count it).
pub const HLOG_FIGURES: [&str; 3] = ["wakeup_latency", "execution", "sensor_to_command"];

/// Bytes of telemetry buffered before a write (the file is flushed after each drain too).
const CSV_BUFFER: usize = 1 << 20;

fn rt_error(e: armloop_rt::RtError) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

/// What the writer thread writes.
#[derive(Debug, Clone, Default)]
pub struct WriterConfig {
    /// Run folder (`None`: statistics only, no file).
    pub dir: Option<PathBuf>,
    /// Rollover of `telemetry.csv` and the `.hlog` files.
    pub rotation: RotationPolicy,
    /// Service mode: `controller-report.json` rewritten this often (ns).
    pub report_every_ns: Option<u64>,
}

/// The loop's end of the ring.
pub struct TelemetrySink {
    producer: rtrb::Producer<TelemetryFrame>,
    /// Frames that found the ring full (should stay 0; reported).
    pub dropped: u64,
    done: Arc<AtomicBool>,
}

impl TelemetrySink {
    /// Queues one frame without blocking or allocating.
    pub fn push(&mut self, frame: TelemetryFrame) {
        if self.producer.push(frame).is_err() {
            self.dropped += 1;
        }
    }
}

/// What the writer thread produced.
#[derive(Debug, Clone, Copy)]
pub struct WriterResult {
    pub rows: u64,
    pub tracking: TrackingSummary,
}

/// The writer thread's handle.
pub struct TelemetryWriter {
    handle: JoinHandle<std::io::Result<WriterResult>>,
    done: Arc<AtomicBool>,
    path: PathBuf,
    statics: mpsc::Sender<LiveStatic>,
}

/// Creates the ring and starts the writer thread (which writes `dir/telemetry.csv`, or only
/// accumulates statistics when `dir` is `None`), one file per stream.
pub fn start(dir: Option<&Path>) -> std::io::Result<(TelemetrySink, TelemetryWriter)> {
    start_with(WriterConfig {
        dir: dir.map(Path::to_path_buf),
        ..WriterConfig::default()
    })
}

/// [`start`] with rotation and the periodic report.
pub fn start_with(cfg: WriterConfig) -> std::io::Result<(TelemetrySink, TelemetryWriter)> {
    let (producer, mut consumer) = rtrb::RingBuffer::<TelemetryFrame>::new(RING_FRAMES);
    let done = Arc::new(AtomicBool::new(false));
    let path = cfg
        .dir
        .as_ref()
        .map(|d| d.join(CSV_FILE))
        .unwrap_or_default();
    let now = MonotonicClock.now_ns();
    let mut out = match cfg.dir.as_deref() {
        Some(d) => Some(
            RotatingFile::create(
                d,
                CSV_FILE,
                format!("{CSV_HEADER}\n").as_bytes(),
                cfg.rotation,
                now,
                CSV_BUFFER,
            )
            .map_err(rt_error)?,
        ),
        None => None,
    };
    let mut hlog = match cfg.dir.as_deref() {
        Some(d) => Some(
            armloop_rt::IntervalRecorder::new(
                &HLOG_FIGURES,
                DEFAULT_INTERVAL_NS,
                HlogOutput {
                    dir: d.to_path_buf(),
                    comment: "controller".to_string(),
                    rotation: cfg.rotation,
                },
            )
            .map_err(rt_error)?,
        ),
        None => None,
    };
    let (statics_tx, statics_rx) = mpsc::channel::<LiveStatic>();
    let mut live = match (cfg.dir.as_deref(), cfg.report_every_ns) {
        (Some(d), Some(every_ns)) => {
            Some(LiveReport::new(d, every_ns).map_err(|e| std::io::Error::other(e.to_string()))?)
        }
        _ => None,
    };
    let done_w = Arc::clone(&done);
    let handle = std::thread::Builder::new()
        .name("telemetry-writer".to_string())
        .spawn(move || -> std::io::Result<WriterResult> {
            let mut stats = TrackingStats::default();
            let mut rows = 0u64;
            let mut last_sensor_sequence = 0u64;
            let mut row = Vec::with_capacity(512);
            loop {
                // Read the flag before draining: everything pushed before it was set is drained.
                let finished = done_w.load(Ordering::Acquire);
                let mut wrote = false;
                while let Ok(f) = consumer.pop() {
                    stats.add_frame(&f);
                    rows += 1;
                    let fresh = f.sensor_sequence != 0 && f.sensor_sequence != last_sensor_sequence;
                    if let Some(w) = out.as_mut() {
                        row.clear();
                        write_row(&mut row, &f)?;
                        w.write_record(&row, f.release_ns).map_err(rt_error)?;
                        wrote = true;
                    }
                    if let Some(h) = hlog.as_mut() {
                        h.record(0, f.release_ns, f.wakeup_latency_ns)
                            .map_err(rt_error)?;
                        h.record(1, f.release_ns, f.execution_ns)
                            .map_err(rt_error)?;
                        if fresh {
                            h.record(2, f.release_ns, f.sensor_to_command_ns)
                                .map_err(rt_error)?;
                        }
                    }
                    if let Some(l) = live.as_mut() {
                        l.add(&f, fresh);
                    }
                    last_sensor_sequence = f.sensor_sequence;
                }
                if wrote {
                    if let Some(w) = out.as_mut() {
                        w.flush().map_err(rt_error)?;
                    }
                }
                if finished {
                    break;
                }
                if let Some(l) = live.as_mut() {
                    if let Ok(st) = statics_rx.try_recv() {
                        l.begin(st);
                    }
                    l.maybe_write(MonotonicClock.now_ns(), rows, &stats);
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            if let Some(w) = out.as_mut() {
                w.flush().map_err(rt_error)?;
            }
            if let Some(h) = hlog.as_mut() {
                h.finish().map_err(rt_error)?;
            }
            Ok(WriterResult {
                rows,
                tracking: stats.summary(),
            })
        })?;
    Ok((
        TelemetrySink {
            producer,
            dropped: 0,
            done: Arc::clone(&done),
        },
        TelemetryWriter {
            handle,
            done,
            path,
            statics: statics_tx,
        },
    ))
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1_000.0
}

/// Writes one `telemetry.csv` row for `f` (the daemon's writer thread and the offline
/// simulator write rows the same way; the header is [`CSV_HEADER`]).
pub fn write_row(w: &mut impl Write, f: &TelemetryFrame) -> std::io::Result<()> {
    writeln!(
        w,
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        f.t_s,
        f.cycle,
        f.q[0],
        f.q[1],
        f.dq[0],
        f.dq[1],
        f.q_ref[0],
        f.q_ref[1],
        f.x[0],
        f.x[1],
        f.x_ref[0],
        f.x_ref[1],
        f.tau[0],
        f.tau[1],
        us(f.wakeup_latency_ns),
        us(f.execution_ns),
        us(f.sensor_to_command_ns),
        us(f.round_trip_ns),
        f.sensor_sequence,
        f.sensor_status,
        f.command_flags
    )
}

impl TelemetryWriter {
    /// Hands the periodic report what is known once the loop is set up (ignored without one).
    pub fn begin_live(&self, st: LiveStatic) {
        let _ = self.statics.send(st);
    }

    /// Tells the writer that no more frames come, waits until it drained and flushed everything.
    pub fn finish(self, sink: TelemetrySink) -> std::io::Result<WriterResult> {
        drop(sink);
        self.done.store(true, Ordering::Release);
        let path = self.path;
        self.handle.join().unwrap_or_else(|_| {
            Err(std::io::Error::other(format!(
                "telemetry writer for {} panicked",
                path.display()
            )))
        })
    }
}

impl Drop for TelemetrySink {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Release);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cycle before the controller's first sensor frame has no measured tip (its `x` is the
    /// forward kinematics of q = 0): it is logged, but it is not a tracking error. Counting it
    /// added one 94 mm "error" to every run whose driver starts after the controller
    /// (`hw-driver`), and its RMS then failed the 20 % comparison with the direct emulator.
    #[test]
    fn cycles_before_the_first_sensor_frame_are_not_tracking_errors() {
        let (mut sink, writer) = start(None).unwrap();
        let mut before = TelemetryFrame::zeroed();
        before.x = [0.3, 0.0];
        before.x_ref = [0.2, 0.05];
        sink.push(before);
        let mut measured = TelemetryFrame::zeroed();
        measured.sensor_sequence = 1;
        measured.x = [0.2, 0.05];
        measured.x_ref = [0.2, 0.051];
        sink.push(measured);
        let r = writer.finish(sink).unwrap();
        assert_eq!(r.rows, 2, "both cycles are logged");
        assert_eq!(
            r.tracking.samples, 1,
            "only the measured cycle is a tracking sample"
        );
        assert!(
            (r.tracking.max_error_m - 0.001).abs() < 1e-12,
            "{:?}",
            r.tracking
        );
    }
}
