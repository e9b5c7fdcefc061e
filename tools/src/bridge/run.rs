//! The bridge's loop: opens the zenoh session, rescans the live arms about once a second
//! (bridging each that appears, dropping each that goes), pumps every arm every few ms, and
//! publishes the host summary about once a second, until SIGINT/SIGTERM.

use super::arms::ArmLink;
use super::config::{zenoh_config, BridgeConfig};
use super::encoding::{encode_json, key, local_host_name, validate_host, Stream, WireSummary};
use super::error::{one_line, BridgeError};
use crate::monitor::feed::live_arms;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use zenoh::bytes::Encoding;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

/// How often every arm's subscribers are drained. ASSUMPTION (a choice): 5 ms, so a batch
/// holds about 5 frames at 1 kHz and 50 at 10 kHz (one zenoh message instead of one per
/// frame), well inside the 256-frame subscriber buffer (256 ms at 1 kHz, 25.6 ms at 10 kHz)
/// that a host stall must exceed before the bridge loses frames.
pub const POLL: Duration = Duration::from_millis(5);
/// How often the live arms are listed again and the summary is published.
pub const RESCAN: Duration = Duration::from_secs(1);

/// The host name the bridge publishes under.
pub fn host_name(cfg: &BridgeConfig) -> Result<String, BridgeError> {
    match &cfg.host {
        Some(h) => {
            validate_host(h)?;
            Ok(h.clone())
        }
        None => Ok(local_host_name()?),
    }
}

/// Runs the bridge until `stop` is raised.
pub fn run(cfg: &BridgeConfig, stop: &armloop_rt::TerminationFlag) -> Result<(), BridgeError> {
    let host = host_name(cfg)?;
    let config = zenoh_config(cfg, &host)?;
    let session = zenoh::open(config).wait().map_err(|e| BridgeError::Open {
        reason: one_line(e),
    })?;
    let summary_key = key(&host, "", Stream::Summary)?;
    let summary = session
        .declare_publisher(summary_key.clone())
        .encoding(Encoding::APPLICATION_JSON)
        .congestion_control(CongestionControl::Drop)
        .wait()
        .map_err(|e| BridgeError::Publisher {
            key: summary_key,
            reason: e.to_string(),
        })?;
    eprintln!(
        "armloop bridge: host {host}, telemetry {}, publishing under armloop/{host}/{}",
        cfg.rate.describe(),
        match &cfg.remote_control {
            None => ", remote control off".to_string(),
            Some(rc) => format!(", remote control over TLS for {}", rc.allow_cn.join(", ")),
        }
    );
    let mut arms: BTreeMap<String, ArmLink> = BTreeMap::new();
    // The last error of an arm that could not be bridged: said once, tried again each rescan.
    let mut refused: BTreeMap<String, String> = BTreeMap::new();
    let mut next_scan = Instant::now();
    let mut window_start = Instant::now();
    while !stop.is_raised() {
        let now = Instant::now();
        if now >= next_scan {
            next_scan = now + RESCAN;
            rescan(&session, &host, cfg, &mut arms, &mut refused);
            let window_s = now.duration_since(window_start).as_secs_f64();
            window_start = now;
            let doc = WireSummary {
                version: super::encoding::JSON_VERSION,
                host: host.clone(),
                telemetry: cfg.rate.describe(),
                arms: arms.values_mut().map(|a| a.summary(window_s)).collect(),
            };
            // A summary that cannot be sent now is superseded by the next one.
            let _ = summary.put(encode_json(&doc)).wait();
        }
        for link in arms.values_mut() {
            link.pump();
        }
        std::thread::sleep(POLL);
    }
    // The arms' subscribers and publishers go first, then the session.
    drop(arms);
    let _ = session.close().wait();
    Ok(())
}

/// Bridges every live arm not bridged yet and drops every bridged arm that is no longer live.
fn rescan(
    session: &zenoh::Session,
    host: &str,
    cfg: &BridgeConfig,
    arms: &mut BTreeMap<String, ArmLink>,
    refused: &mut BTreeMap<String, String>,
) {
    let live = live_arms();
    arms.retain(|arm, _| {
        let keep = live.contains(arm);
        if !keep {
            // Dropping the link drops its subscribers, its publishers and (with remote
            // control) its per-arm server.
            eprintln!("armloop bridge: arm {arm} is gone");
        }
        keep
    });
    refused.retain(|arm, _| live.contains(arm));
    for arm in &live {
        if arms.contains_key(arm) {
            continue;
        }
        match ArmLink::open(session, host, arm, cfg.rate, cfg.remote_control.is_some()) {
            Ok(link) => {
                eprintln!("armloop bridge: arm {arm} bridged");
                refused.remove(arm);
                arms.insert(arm.clone(), link);
            }
            Err(e) => {
                if refused.get(arm) != Some(&e) {
                    eprintln!(
                        "armloop bridge: arm {arm} not bridged (tried again each second): {e}"
                    );
                    refused.insert(arm.clone(), e);
                }
            }
        }
    }
}

/// `armloop bridge`: exit 0 after SIGINT/SIGTERM, 2 when it could not start (one line why).
pub fn command(cfg: &BridgeConfig) -> std::process::ExitCode {
    let stop = match armloop_rt::install_termination_flag() {
        Ok(s) => s,
        Err(e) => {
            eprintln!(
                "armloop bridge: error: {}",
                BridgeError::Signals(e.to_string())
            );
            return std::process::ExitCode::from(2);
        }
    };
    match run(cfg, &stop) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("armloop bridge: error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}
