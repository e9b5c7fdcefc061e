//! The soak's subscriber thread: it subscribes to the arm's telemetry, sensor, status and
//! events channels (its own iceoryx2 node `armloop-soak/<arm>`, SCHED_OTHER, never on a
//! loop's path) and feeds every frame into the shared [`Tracker`] every few ms. Telemetry
//! holds 256 frames per subscriber (256 ms at 1 kHz): a soak starved for longer misses
//! frames, which the tracker counts as the soak's own misses, not as the loop's loss.

use super::track::{Status, Tracker};
use crate::error::ToolError;
use armloop_rt::{Clock, MonotonicClock, TerminationFlag};
use ipc_types::{create_node, open_service, EventFrame, SensorFrame, StatusFrame, TelemetryFrame};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// How often the thread drains its subscribers.
const POLL: Duration = Duration::from_millis(5);

/// Starts the thread; it ends when `stop` is raised. Returns once every subscriber exists,
/// or the reason one could not be made.
pub fn spawn(
    arm: &str,
    tracker: Arc<Mutex<Tracker>>,
    stop: TerminationFlag,
) -> Result<JoinHandle<()>, ToolError> {
    let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(), ToolError>>();
    let arm = arm.to_string();
    let handle = std::thread::Builder::new()
        .name("soak-watch".to_string())
        .spawn(move || {
            // iceoryx2's ports stay in the thread that made them.
            let subs = (|| -> Result<_, ToolError> {
                let node = create_node("armloop-soak", &arm)?;
                let sub_err = |what: &str, e: String| ToolError::Service {
                    what: format!("armloop soak: the {what} subscriber"),
                    reason: e,
                };
                let telemetry = open_service::<TelemetryFrame>(&node, &arm)?
                    .subscriber_builder()
                    .create()
                    .map_err(|e| sub_err("telemetry", format!("{e:?}")))?;
                let sensor = open_service::<SensorFrame>(&node, &arm)?
                    .subscriber_builder()
                    .create()
                    .map_err(|e| sub_err("sensor", format!("{e:?}")))?;
                let status = open_service::<StatusFrame>(&node, &arm)?
                    .subscriber_builder()
                    .create()
                    .map_err(|e| sub_err("status", format!("{e:?}")))?;
                let events = open_service::<EventFrame>(&node, &arm)?
                    .subscriber_builder()
                    .create()
                    .map_err(|e| sub_err("events", format!("{e:?}")))?;
                Ok((node, telemetry, sensor, status, events))
            })();
            let (_node, telemetry, sensor, status, events) = match subs {
                Ok(s) => {
                    let _ = ready_tx.send(Ok(()));
                    s
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                    return;
                }
            };
            let mut clock = MonotonicClock;
            let mut tel_buf: Vec<TelemetryFrame> = Vec::with_capacity(1024);
            let mut sen_buf: Vec<SensorFrame> = Vec::with_capacity(1024);
            while !stop.is_raised() {
                tel_buf.clear();
                sen_buf.clear();
                while let Ok(Some(s)) = telemetry.receive() {
                    tel_buf.push(*s.payload());
                }
                while let Ok(Some(s)) = sensor.receive() {
                    sen_buf.push(*s.payload());
                }
                let mut stat = Vec::new();
                while let Ok(Some(s)) = status.receive() {
                    stat.push(*s.payload());
                }
                let mut ev = Vec::new();
                while let Ok(Some(s)) = events.receive() {
                    ev.push(*s.payload());
                }
                let now = clock.now_ns();
                // A poisoned lock means the main thread panicked: nothing left to feed.
                let Ok(mut t) = tracker.lock() else {
                    return;
                };
                for f in &tel_buf {
                    t.on_telemetry(
                        f.header.sequence,
                        f.cycle,
                        f.release_ns,
                        f.wakeup_latency_ns,
                    );
                }
                for f in &sen_buf {
                    t.on_sensor(
                        f.header.sequence,
                        f.header.sample_time_ns,
                        f.command_frames_lost,
                    );
                }
                for f in &stat {
                    if let Ok(state) = f.validate() {
                        let s = Status {
                            t_s: t.t_s(now),
                            state,
                            fault: f.fault.or_empty().to_string(),
                            plant_alive: f.plant_alive == 1,
                            cycles: f.cycles,
                            deadline_misses: f.deadline_misses,
                            frames_lost: f.frames_lost,
                        };
                        t.on_status(now, s);
                    }
                }
                for f in &ev {
                    if f.validate().is_ok() {
                        t.on_event(
                            f.header.sample_time_ns,
                            f.source.or_empty(),
                            f.kind.or_empty(),
                            f.reason.or_empty(),
                        );
                    }
                }
                drop(t);
                std::thread::sleep(POLL);
            }
        })
        .map_err(|e| ToolError::Service {
            what: "armloop soak".to_string(),
            reason: format!("cannot start its subscriber thread: {e}"),
        })?;
    match ready_rx.recv() {
        Ok(Ok(())) => Ok(handle),
        Ok(Err(e)) => {
            let _ = handle.join();
            Err(e)
        }
        Err(_) => {
            let _ = handle.join();
            Err(ToolError::Service {
                what: "armloop soak".to_string(),
                reason: "its subscriber thread ended before subscribing".to_string(),
            })
        }
    }
}
