//! One collector thread per arm for `armloop bench --arms`: subscribes to `hil/<arm>/telemetry`
//! and `hil/<arm>/status` (subscribing only: a slow bench changes nothing in the loop), keeps
//! every cycle's sample and every status frame, and shows the newest state to the bench.

use super::arms_proc::monotonic_ns;
use super::arms_stats::{Sample, StatusSample};
use crate::error::ToolError;
use ipc_types::{command_flags, create_node, open_service, ServiceState, StatusFrame};
use ipc_types::{iceoryx2, TelemetryFrame};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// How often the thread drains its subscribers. The telemetry subscriber buffers 256 frames
/// (256 ms at 1 kHz), so a host stall of tens of ms loses nothing; a loss is counted anyway.
const POLL: Duration = Duration::from_millis(5);

/// What one arm's collector gathered.
#[derive(Debug, Default)]
pub struct Collected {
    pub samples: Vec<Sample>,
    pub statuses: Vec<StatusSample>,
}

/// The newest state and fault of the arm (from its status frames).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Latest {
    pub state: String,
    pub fault: String,
    /// When its frame arrived (CLOCK_MONOTONIC, ns).
    pub received_ns: u64,
}

/// A running collector.
pub struct Collector {
    stop: Arc<AtomicBool>,
    latest: Arc<Mutex<Latest>>,
    handle: JoinHandle<Result<Collected, ToolError>>,
}

impl Collector {
    /// Starts the thread for `arm` (its node `armloop-bench/<arm>`, which `armloop status`
    /// does not list as a daemon).
    pub fn start(arm: &str) -> Result<Self, ToolError> {
        let stop = Arc::new(AtomicBool::new(false));
        let latest = Arc::new(Mutex::new(Latest::default()));
        let (s, l, a) = (stop.clone(), latest.clone(), arm.to_string());
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let handle = std::thread::Builder::new()
            .name(format!("bench-{arm}"))
            .spawn(move || collect(&a, &s, &l, ready_tx))
            .map_err(|e| ToolError::RunFailed(format!("cannot start a collector thread: {e}")))?;
        // The subscribers exist before the caller sends the first request.
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Self {
                stop,
                latest,
                handle,
            }),
            Ok(Err(e)) => Err(e),
            Err(_) => match handle.join() {
                Ok(Err(e)) => Err(e),
                _ => Err(ToolError::RunFailed(
                    "a collector thread ended during start-up".to_string(),
                )),
            },
        }
    }

    /// The newest state seen.
    pub fn latest(&self) -> Latest {
        self.latest.lock().map(|l| l.clone()).unwrap_or_default()
    }

    /// Stops the thread and returns what it gathered.
    pub fn finish(self) -> Result<Collected, ToolError> {
        self.stop.store(true, Ordering::Relaxed);
        self.handle
            .join()
            .map_err(|_| ToolError::RunFailed("a collector thread panicked".to_string()))?
    }
}

fn collect(
    arm: &str,
    stop: &AtomicBool,
    latest: &Mutex<Latest>,
    ready: std::sync::mpsc::Sender<Result<(), ToolError>>,
) -> Result<Collected, ToolError> {
    let opened = (|| {
        let node = create_node("armloop-bench", arm)?;
        let telemetry = open_service::<TelemetryFrame>(&node, arm)?
            .subscriber_builder()
            .create()
            .map_err(|e| sub_error(arm, "telemetry", e))?;
        let status = open_service::<StatusFrame>(&node, arm)?
            .subscriber_builder()
            .create()
            .map_err(|e| sub_error(arm, "status", e))?;
        Ok::<_, ToolError>((node, telemetry, status))
    })();
    let (_node, telemetry, status) = match opened {
        Ok(x) => {
            let _ = ready.send(Ok(()));
            x
        }
        Err(e) => {
            let _ = ready.send(Err(e));
            return Ok(Collected::default());
        }
    };
    let mut out = Collected {
        samples: Vec::with_capacity(1 << 16),
        statuses: Vec::new(),
    };
    while !stop.load(Ordering::Relaxed) {
        while let Ok(Some(t)) = telemetry.receive() {
            out.samples.push(sample(t.payload()));
        }
        while let Ok(Some(s)) = status.receive() {
            let f = s.payload();
            let Ok(state) = f.validate() else { continue };
            let st = StatusSample {
                received_ns: monotonic_ns(),
                state: ServiceState::as_str(state).to_string(),
                fault: f.fault.or_empty().to_string(),
                deadline_misses: f.deadline_misses,
                frames_lost: f.frames_lost,
            };
            if let Ok(mut l) = latest.lock() {
                l.state = st.state.clone();
                l.fault = st.fault.clone();
                l.received_ns = st.received_ns;
            }
            out.statuses.push(st);
        }
        std::thread::sleep(POLL);
    }
    Ok(out)
}

/// One telemetry frame as the statistics read it.
fn sample(f: &TelemetryFrame) -> Sample {
    let energized =
        f.command_flags & command_flags::ENABLE != 0 && f.command_flags & command_flags::BRAKE == 0;
    Sample {
        release_ns: f.release_ns,
        wakeup_ns: f.wakeup_latency_ns,
        published_ns: f.header.publish_time_ns,
        cycle: f.cycle,
        sequence: f.header.sequence,
        energized,
        error_m: (f.x_ref[0] - f.x[0]).hypot(f.x_ref[1] - f.x[1]),
    }
}

fn sub_error(
    arm: &str,
    what: &str,
    e: iceoryx2::port::subscriber::SubscriberCreateError,
) -> ToolError {
    ToolError::RunFailed(format!("cannot subscribe to hil/{arm}/{what}: {e:?}"))
}
