//! The iceoryx2 floor of `armloop bench`: a raw ping-pong between two processes over the very
//! channels and events armloop uses (`hil/<arm>/sensor` + `sensor_event` one way,
//! `hil/<arm>/command` + `command_event` back), without any controller or plant logic.
//! The ping side runs periodically in the bench process; the pong side is the `armloop`
//! binary re-executed with the hidden `__pong` subcommand.

use crate::error::ToolError;
use armloop_rt::{
    apply_rt_setup, Clock, LatencyHistogram, MonotonicClock, Percentiles, RtReport, RtRequest,
    TerminationFlag, Ticker,
};
use ipc_types::{
    create_node, open_service, CommandFrame, EventKind, EventSignal, EventWait, SensorFrame,
};

/// A ping frame with this status asks the pong side to exit.
const STOP_STATUS: u32 = u32::MAX;

/// What the ping side measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PingPongRun {
    /// Ping published → matching pong received (µs).
    pub round_trip_us: Percentiles,
    /// Pings sent while measuring.
    pub sent: u64,
    /// Pings whose pong did not come within half a period.
    pub unanswered: u64,
    pub rt: RtReport,
}

fn ipc(e: ipc_types::IpcError) -> ToolError {
    ToolError::RunFailed(e.to_string())
}

fn port_err(what: &str, e: impl std::fmt::Display) -> ToolError {
    ToolError::RunFailed(format!("ping-pong {what}: {e}"))
}

/// The pong side: answers every ping until asked to stop, `max_s` passed, or SIGTERM.
pub fn run_pong(arm: &str, rt: &RtRequest, max_s: f64) -> Result<(), ToolError> {
    let stop = armloop_rt::install_termination_flag()?;
    let node = create_node("bench-pong", arm).map_err(ipc)?;
    let pings = open_service::<SensorFrame>(&node, arm)
        .map_err(ipc)?
        .subscriber_builder()
        .create()
        .map_err(|e| port_err("subscriber", e))?;
    let pongs = open_service::<CommandFrame>(&node, arm)
        .map_err(ipc)?
        .publisher_builder()
        .create()
        .map_err(|e| port_err("publisher", e))?;
    let wake = EventWait::attach(&node, arm, EventKind::SensorEvent).map_err(ipc)?;
    let answer = EventSignal::attach(&node, arm, EventKind::CommandEvent).map_err(ipc)?;
    let (_guard, _rt) = apply_rt_setup("pong", rt);
    let end = MonotonicClock::now() + (max_s * 1e9) as u64;
    while !stop.is_raised() && MonotonicClock::now() < end {
        wake.wait(100_000_000);
        while let Ok(Some(s)) = pings.receive() {
            let f = *s.payload();
            if f.status == STOP_STATUS {
                return Ok(());
            }
            let mut c = CommandFrame::zeroed();
            c.header.sequence = f.header.sequence;
            c.header.echo_sequence = f.header.sequence;
            c.header.echo_sample_time_ns = f.header.sample_time_ns;
            let _ = pongs.send_copy(c);
            answer.notify();
        }
    }
    Ok(())
}

/// The ping side: waits (up to 10 s) for the pong process to answer, then pings every
/// `period_ns` for `duration_ns` with the real-time set-up `rt` and records each round trip.
pub fn run_ping(
    arm: &str,
    period_ns: u64,
    duration_ns: u64,
    rt: &RtRequest,
    stop: &TerminationFlag,
) -> Result<PingPongRun, ToolError> {
    let node = create_node("bench-ping", arm).map_err(ipc)?;
    let pings = open_service::<SensorFrame>(&node, arm)
        .map_err(ipc)?
        .publisher_builder()
        .create()
        .map_err(|e| port_err("publisher", e))?;
    let pongs = open_service::<CommandFrame>(&node, arm)
        .map_err(ipc)?
        .subscriber_builder()
        .create()
        .map_err(|e| port_err("subscriber", e))?;
    let signal = EventSignal::attach(&node, arm, EventKind::SensorEvent).map_err(ipc)?;
    let answers = EventWait::attach(&node, arm, EventKind::CommandEvent).map_err(ipc)?;
    let mut clock = MonotonicClock;
    let mut seq = 0u64;
    let ping = |seq: u64, status: u32, clock: &mut MonotonicClock| {
        let mut f = SensorFrame::zeroed();
        f.header.sequence = seq;
        f.status = status;
        f.header.sample_time_ns = clock.now_ns();
        let _ = pings.send_copy(f);
        signal.notify();
        f.header.sample_time_ns
    };
    // Connect: ping every 10 ms until the first echo.
    let connect_end = clock.now_ns() + 10_000_000_000;
    let mut connected = false;
    while !connected && clock.now_ns() < connect_end && !stop.is_raised() {
        seq += 1;
        ping(seq, 0, &mut clock);
        answers.wait(10_000_000);
        while let Ok(Some(s)) = pongs.receive() {
            connected |= s.payload().header.echo_sequence != 0;
        }
    }
    if !connected {
        return Err(ToolError::RunFailed(
            "the pong process never answered (10 s)".to_string(),
        ));
    }
    let (_guard, rt_report) = apply_rt_setup("ping", rt);
    let mut hist = LatencyHistogram::new()?;
    let (mut sent, mut unanswered) = (0u64, 0u64);
    let t0 = (clock.now_ns() / period_ns + 2) * period_ns;
    let mut ticker = Ticker::new(t0, period_ns)?;
    let end = t0 + duration_ns;
    while !stop.is_raised() {
        let Some(release) = ticker.wait_next(&mut clock) else {
            continue;
        };
        if release.release_ns >= end {
            break;
        }
        seq += 1;
        sent += 1;
        answers.drain();
        let t_send = ping(seq, 0, &mut clock);
        let deadline = release.release_ns + period_ns / 2;
        let mut answered = false;
        while !answered {
            let now = clock.now_ns();
            if now >= deadline {
                break;
            }
            answers.wait(deadline - now);
            while let Ok(Some(s)) = pongs.receive() {
                if s.payload().header.echo_sequence == seq {
                    hist.record_ns(clock.now_ns().saturating_sub(t_send));
                    answered = true;
                }
            }
        }
        if !answered {
            unanswered += 1;
        }
    }
    ping(seq + 1, STOP_STATUS, &mut clock);
    Ok(PingPongRun {
        round_trip_us: hist.percentiles_us(),
        sent,
        unanswered,
        rt: rt_report,
    })
}
