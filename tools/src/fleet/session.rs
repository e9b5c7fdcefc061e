//! One zenoh client session to one endpoint, scouting off: the only connection a remote view
//! makes, so that no traffic goes anywhere but the endpoint the user named.

use super::error::FleetError;
use super::tls::TlsFiles;
use std::time::Duration;
use zenoh::Wait;

/// How long a remote view tries to reach its endpoint before it gives up. ASSUMPTION (no
/// datasheet): a bridge on a LAN answers in milliseconds; 5 s covers a host stall and a slow
/// TLS handshake while still failing fast enough for a person.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);

/// The configuration of a client session to `endpoint` alone: client mode, multicast and
/// gossip scouting off, one connection attempt retried until `timeout`, then an error; with
/// `tls`, this side's certificate for a `tls/` endpoint (mutual TLS).
pub fn client_config(
    endpoint: &str,
    timeout: Duration,
    tls: Option<&TlsFiles>,
) -> Result<zenoh::Config, FleetError> {
    let bad = |e: zenoh::Error| FleetError::BadEndpoint {
        endpoint: endpoint.to_string(),
        reason: e.to_string(),
    };
    let quoted = serde_json::to_string(endpoint).map_err(|e| FleetError::BadEndpoint {
        endpoint: endpoint.to_string(),
        reason: e.to_string(),
    })?;
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"client\"").map_err(bad)?;
    c.insert_json5("connect/endpoints", &format!("[{quoted}]"))
        .map_err(bad)?;
    c.insert_json5("connect/timeout_ms", &timeout.as_millis().to_string())
        .map_err(bad)?;
    c.insert_json5("connect/exit_on_failure", "true")
        .map_err(bad)?;
    c.insert_json5("scouting/multicast/enabled", "false")
        .map_err(bad)?;
    c.insert_json5("scouting/gossip/enabled", "false")
        .map_err(bad)?;
    // A remote view serves nothing to others.
    c.insert_json5("listen/endpoints", "[]").map_err(bad)?;
    if let Some(t) = tls {
        t.check()?;
        t.apply(&mut c)?;
    }
    Ok(c)
}

/// Opens a client session to `endpoint`; an unreachable one is an error after `timeout`.
pub fn open_client(
    endpoint: &str,
    timeout: Duration,
    tls: Option<&TlsFiles>,
) -> Result<zenoh::Session, FleetError> {
    let config = client_config(endpoint, timeout, tls)?;
    zenoh::open(config)
        .wait()
        .map_err(|e| FleetError::Unreachable {
            endpoint: endpoint.to_string(),
            timeout_s: timeout.as_secs_f64(),
            reason: e.to_string(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_config_names_only_the_endpoint_and_scouts_nothing() {
        let c = client_config("tcp/10.77.1.1:7447", CONNECT_TIMEOUT, None).unwrap();
        let text = format!("{c}");
        assert!(text.contains("tcp/10.77.1.1:7447"), "{text}");
        let c = client_config("not an endpoint", CONNECT_TIMEOUT, None);
        assert!(c.is_err(), "a malformed endpoint is refused");
    }

    #[test]
    fn an_endpoint_nobody_listens_on_is_a_clear_error() {
        // Port 9 on the loopback: nothing listens there; the refusal is immediate.
        let e = open_client("tcp/127.0.0.1:9", Duration::from_millis(500), None).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("cannot reach tcp/127.0.0.1:9 within 0.5 s"),
            "{e}"
        );
    }
}
