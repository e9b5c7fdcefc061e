//! `armloop status --zenoh ENDPOINT`: every arm of every host the bridge at ENDPOINT reaches,
//! one line per `host/arm` with the columns of the local `armloop status` (the process and
//! its pid, then the controller's state, law, uptime, period, cycles, deadline misses, frames
//! lost, plant, q), from the arms' `status` keys and the hosts' `summary` keys.

use super::arms::{ArmId, Discovery};
use super::error::FleetError;
use super::session;
use super::tls::TlsFiles;
use crate::bridge::encoding::{ArmSummary, WireStatus};
use std::time::Duration;

/// How long to wait for the first arm (status at 5 Hz, summary about once a second).
const ARM_WAIT: Duration = Duration::from_secs(5);
/// After the first arm, how long to listen for the rest and for every host's summary.
const SETTLE: Duration = Duration::from_millis(1200);

/// The controller's answer to `status`, in the words `armloop ctl ARM status` prints
/// (controller/src/service/server.rs, `describe`).
pub fn describe(s: &WireStatus) -> String {
    format!(
        "state {}{}, law {}, uptime {:.1} s, period {} us, cycles {}, deadline misses {}, frames lost {}, plant {}, q = ({:.4}, {:.4}) rad",
        s.state,
        if s.fault.is_empty() {
            String::new()
        } else {
            format!(" ({})", s.fault)
        },
        if s.law.is_empty() { "none" } else { &s.law },
        s.uptime_ns as f64 * 1e-9,
        s.period_ns / 1000,
        s.cycles,
        s.deadline_misses,
        s.frames_lost,
        if s.plant_alive { "alive" } else { "dead" },
        s.q[0],
        s.q[1],
    )
}

/// The bridge's own line about an arm's telemetry, from its host's summary.
fn bridge_line(a: &ArmSummary, rate: &str) -> String {
    format!(
        "bridge telemetry in {:.0} Hz, out {:.0} Hz (rate {rate}), lost {}",
        a.telemetry_in_hz, a.telemetry_out_hz, a.telemetry_lost
    )
}

/// The listing: one line per arm (`host/arm: controller pid N`), then its status.
pub fn render(d: &Discovery, arms: &[ArmId]) -> String {
    let Ok(fleet) = d.fleet.lock() else {
        return String::new();
    };
    let mut out = String::new();
    for id in arms {
        let status = fleet.status.get(id).map(|(s, _)| s);
        let summary = fleet.summary.get(&id.host).map(|(s, _)| s);
        let in_summary = summary.and_then(|s| s.arms.iter().find(|a| a.arm == id.arm));
        let procs = match status {
            Some(s) => format!("controller-service pid {}", s.pid),
            None => "controller (no status: a batch run or a daemon alone)".to_string(),
        };
        out.push_str(&format!("{}: {procs}\n", id.label()));
        if let Some(s) = status {
            out.push_str(&format!("  {}\n", describe(s)));
        }
        if let (Some(a), Some(sum)) = (in_summary, summary) {
            out.push_str(&format!("  {}\n", bridge_line(a, &sum.telemetry)));
        }
    }
    out
}

/// Connects (with `tls`, as that certificate), waits for the arms, returns the listing.
pub fn collect(endpoint: &str, tls: Option<&TlsFiles>) -> Result<String, FleetError> {
    let session = session::open_client(endpoint, session::CONNECT_TIMEOUT, tls)?;
    let mut d = Discovery::new(&session, endpoint)?;
    let (_, found) = d.wait_for(ARM_WAIT, |arms| !arms.is_empty());
    if !found {
        return Err(FleetError::NoArm {
            endpoint: endpoint.to_string(),
            waited_s: ARM_WAIT.as_secs_f64(),
        });
    }
    // Every host of an arm seen has its summary, or the settle time passed.
    let fleet = std::sync::Arc::clone(&d.fleet);
    let (arms, _) = d.wait_for(SETTLE, |arms| {
        fleet
            .lock()
            .map(|f| arms.iter().all(|a| f.summary.contains_key(&a.host)))
            .unwrap_or(true)
    });
    let text = render(&d, &arms);
    drop(d);
    // Closing politely tells the bridge at once; a dropped session would time out there.
    use zenoh::Wait;
    let _ = session.close().wait();
    Ok(text)
}

/// `armloop status --zenoh ENDPOINT`: exit 0 with the listing, 1 with one line on stderr.
pub fn command(endpoint: &str, tls: Option<&TlsFiles>) -> std::process::ExitCode {
    match collect(endpoint, tls) {
        Ok(text) => {
            print!("{text}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("armloop status: {e}");
            std::process::ExitCode::from(1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_status_reads_as_the_controllers_own_answer() {
        let s = WireStatus {
            version: 1,
            host: "rig-a".to_string(),
            arm: "zb1".to_string(),
            sequence: 3,
            t_ns: 1,
            pid: 42,
            state: "faulted".to_string(),
            fault: "sensor_stale".to_string(),
            law: "method1".to_string(),
            plant_alive: false,
            uptime_ns: 12_340_000_000,
            period_ns: 1_000_000,
            cycles: 12_340,
            deadline_misses: 2,
            frames_lost: 0,
            q: [0.1, -0.25],
            dq: [0.0, 0.0],
        };
        assert_eq!(
            describe(&s),
            "state faulted (sensor_stale), law method1, uptime 12.3 s, period 1000 us, cycles 12340, deadline misses 2, frames lost 0, plant dead, q = (0.1000, -0.2500) rad"
        );
    }
}
