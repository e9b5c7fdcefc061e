//! The controller daemon in service mode (`controller --service`): the same set-up, loop and
//! brake tail as a batch run, but the loop runs until SIGINT/SIGTERM, starts parked (braked,
//! no fault) and takes its plans from the service thread (crate::service) at cycle
//! boundaries. A latched fault does not end it: it stays braked until a `rearm`.

use super::inject::FaultInjection;
use super::{check_scenario, guarded_loop, live_static, report, setup};
use crate::error::ControllerError;
use crate::report::ControllerReport;
use crate::service::{
    spawn_server, Preparer, ServiceLoop, Shared, CHANGE_RING, EVENT_RING, RETIRED_RING,
};
use armloop_rt::{Clock, MonotonicClock, TerminationFlag};
use scenarios::Scenario;
use std::path::Path;
use std::sync::Arc;

/// The event log's name in the run folder: one JSON object a line per controller event
/// (`t_ns`, `source`, `kind`, `reason`, `value`), as the service thread publishes it.
pub const EVENT_LOG: &str = "events.jsonl";
/// Bytes buffered before an event line is written (each line is flushed at once).
const EVENT_LOG_BUFFER: usize = 8 * 1024;

/// Runs the service-mode controller for `scenario` until `stop` is raised.
pub fn run_controller_service(
    scenario: &Scenario,
    file: &str,
    out: Option<&Path>,
    stop: &TerminationFlag,
    inject: &FaultInjection,
) -> Result<ControllerReport, ControllerError> {
    let mut cycle = check_scenario(scenario, file)?;
    // The safe start: braked and idle until a request (README, Service mode).
    cycle.park();
    let preparer = Preparer::new(scenario, file)?;
    let shared = Arc::new(Shared::default());
    let (change_tx, change_rx) = rtrb::RingBuffer::new(CHANGE_RING);
    let (retired_tx, retired_rx) = rtrb::RingBuffer::new(RETIRED_RING);
    let (event_tx, event_rx) = rtrb::RingBuffer::new(EVENT_RING);
    let event_log = match out {
        Some(dir) => Some(
            armloop_rt::RotatingFile::create(
                dir,
                EVENT_LOG,
                b"",
                scenario.output.rotation(true),
                MonotonicClock.now_ns(),
                EVENT_LOG_BUFFER,
            )
            .map_err(|e| ControllerError::Output {
                file: dir.join(EVENT_LOG).display().to_string(),
                reason: e.to_string(),
            })?,
        ),
        None => None,
    };
    // Spawned before the real-time set-up, so the thread stays SCHED_OTHER and unpinned.
    let server = spawn_server(
        &scenario.arm_name,
        preparer,
        Arc::clone(&shared),
        change_tx,
        retired_rx,
        event_rx,
        stop,
        MonotonicClock.now_ns(),
        scenario.timing.period_ns(),
        event_log,
    )?;
    let mut service = ServiceLoop::new(change_rx, retired_tx, event_tx, shared);
    let mut d = match setup::set_up(scenario, &mut cycle, out, stop, inject, true) {
        Ok(d) => d,
        Err(e) => {
            stop.raise();
            server.join();
            return Err(e);
        }
    };
    d.writer.begin_live(live_static(scenario, file, &cycle, &d));
    let ended = guarded_loop(
        scenario,
        &mut d,
        &mut cycle,
        u64::MAX,
        stop,
        inject,
        Some(&mut service),
    );
    // The service thread ends with the termination flag (a panic raised it too).
    stop.raise();
    server.join();
    let end = ended?;
    report(scenario, file, &cycle, d, &end, out, 0.0)
}
