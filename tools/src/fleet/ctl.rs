//! `armloop ctl --zenoh ENDPOINT --tls-ca F --tls-cert F --tls-key F HOST/ARM REQUEST`: one
//! request to an arm on another host, through that host's bridge (`armloop bridge
//! --remote-control`), over TLS only; the answer is printed as `armloop ctl` prints a local one.

use super::error::FleetError;
use super::session;
use super::tls::{common_name, TlsFiles};
use crate::bridge::encoding::{decode_json, encode_json, NameError, JSON_VERSION};
use crate::bridge::remote::{control_key, WireAnswer, WireRequest};
use crate::service::ctl::Answer;
use std::time::Duration;
use zenoh::Wait;

/// How long a remote request waits for its answer: the controller's own wait
/// (`crate::service::ctl::ANSWER_TIMEOUT`) plus a second for the network and TLS.
pub const REMOTE_TIMEOUT: Duration =
    Duration::from_secs(crate::service::ctl::ANSWER_TIMEOUT.as_secs() + 1);

/// What to ask, and of whom.
#[derive(Debug, Clone)]
pub struct RemoteRequest<'a> {
    pub endpoint: &'a str,
    pub tls: Option<&'a TlsFiles>,
    /// `HOST/ARM`.
    pub target: &'a str,
    pub request: &'a str,
    pub trajectory: Option<&'a str>,
    pub law: Option<&'a str>,
}

/// `user@host` of this process, as the requester says of itself.
fn who_am_i() -> String {
    let user = std::env::var("USER")
        .or_else(|_| std::env::var("LOGNAME"))
        .unwrap_or_else(|_| format!("uid {}", unsafe { libc::getuid() }));
    let host = crate::bridge::encoding::local_host_name().unwrap_or_else(|_| "?".to_string());
    format!("{user}@{host}")
}

/// Sends the request and returns the answer (the controller's, or the bridge's refusal).
pub fn request(r: &RemoteRequest) -> Result<Answer, FleetError> {
    if !r.endpoint.starts_with("tls/") {
        return Err(FleetError::NotTls {
            endpoint: r.endpoint.to_string(),
        });
    }
    let tls = r.tls.ok_or(FleetError::NoTlsFiles)?;
    let (host, arm) = r.target.split_once('/').ok_or_else(|| FleetError::BadArm {
        given: r.target.to_string(),
        reason: "a remote request names HOST/ARM".to_string(),
    })?;
    let cn = common_name(&tls.cert)?;
    let key = control_key(host, arm, &cn).map_err(|e| match e {
        NameError::CommonName { .. } => FleetError::Tls {
            file: tls.cert.display().to_string(),
            reason: e.to_string(),
        },
        NameError::Host { .. } | NameError::Arm { .. } => FleetError::BadArm {
            given: r.target.to_string(),
            reason: e.to_string(),
        },
    })?;
    let doc = WireRequest {
        version: JSON_VERSION,
        request: r.request.to_string(),
        trajectory: r.trajectory.map(str::to_string),
        law: r.law.map(str::to_string),
        from: who_am_i(),
    };
    let session = session::open_client(r.endpoint, session::CONNECT_TIMEOUT, Some(tls))?;
    let replies = session
        .get(&key)
        .payload(encode_json(&doc))
        .timeout(REMOTE_TIMEOUT)
        .wait()
        .map_err(|e| FleetError::Refused {
            target: r.target.to_string(),
            reason: format!("cannot send the request on {key}: {e}"),
        })?;
    let reply = replies.recv().ok();
    let _ = session.close().wait();
    let reply = reply.ok_or_else(|| FleetError::NoAnswer {
        target: r.target.to_string(),
        waited_s: REMOTE_TIMEOUT.as_secs_f64(),
        cn: cn.clone(),
    })?;
    let sample = reply.result().map_err(|e| FleetError::Refused {
        target: r.target.to_string(),
        reason: format!(
            "the bridge answered with an error: {}",
            String::from_utf8_lossy(&e.payload().to_bytes())
        ),
    })?;
    let a: WireAnswer =
        decode_json("answer", &sample.payload().to_bytes()).map_err(|e| FleetError::Refused {
            target: r.target.to_string(),
            reason: e.to_string(),
        })?;
    Ok(Answer {
        accepted: a.accepted,
        state: if a.state.is_empty() {
            "unknown".to_string()
        } else {
            a.state
        },
        fault: a.fault,
        message: a.message,
    })
}

/// `armloop ctl --zenoh`: exit 0 done, 1 refused, 2 no answer (as the local `armloop ctl`).
pub fn command(r: &RemoteRequest) -> std::process::ExitCode {
    match request(r) {
        Ok(a) if a.accepted => {
            println!("{}", a.render(r.request));
            std::process::ExitCode::SUCCESS
        }
        Ok(a) => {
            eprintln!("{}", a.render(r.request));
            std::process::ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("armloop ctl: {e}");
            std::process::ExitCode::from(2)
        }
    }
}
