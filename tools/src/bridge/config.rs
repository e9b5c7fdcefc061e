//! The bridge's settings (`armloop bridge` flags) and the zenoh configuration built from them:
//! zenoh's defaults, under armloop's (multicast and gossip scouting off, no listener but the
//! ones named), under the `--config` json5 file, under the flags.

use super::decimate::{Rate, DEFAULT_RATE};
use super::error::{one_line, BridgeError};
use super::remote::RemoteControl;
use crate::fleet::TlsFiles;
use std::path::PathBuf;

/// zenoh's role for the bridge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Talks directly to the peers it connects to or that connect to it (the default).
    Peer,
    /// Talks through the one router or peer it connects to.
    Client,
}

impl Mode {
    fn as_str(self) -> &'static str {
        match self {
            Self::Peer => "peer",
            Self::Client => "client",
        }
    }
}

/// What `armloop bridge` was asked.
#[derive(Debug, Clone)]
pub struct BridgeConfig {
    /// `--listen ENDPOINT`: where others connect to this bridge.
    pub listen: Vec<String>,
    /// `--connect ENDPOINT`: routers or peers this bridge connects to.
    pub connect: Vec<String>,
    /// `--config FILE`: a zenoh json5 configuration, under the flags.
    pub config_file: Option<PathBuf>,
    /// `--mode`; `None`: the file's, else peer.
    pub mode: Option<Mode>,
    /// `--telemetry-hz N|all`.
    pub rate: Rate,
    /// `--host NAME`; `None`: gethostname(2).
    pub host: Option<String>,
    /// `--tls-ca`, `--tls-cert`, `--tls-key`: the bridge's certificate for `tls/` endpoints
    /// (mutual TLS: every peer proves a certificate this CA signed).
    pub tls: Option<TlsFiles>,
    /// `--remote-control`: serve the arms' control requests to the named certificates, over
    /// TLS only (`super::remote`). `None` (the default): nothing is served.
    pub remote_control: Option<RemoteControl>,
}

impl Default for BridgeConfig {
    fn default() -> Self {
        Self {
            listen: Vec::new(),
            connect: Vec::new(),
            config_file: None,
            mode: None,
            rate: DEFAULT_RATE,
            host: None,
            tls: None,
            remote_control: None,
        }
    }
}

/// The transports this build of zenoh has (`default-features = false`, tcp and tls).
const PROTOCOLS: [&str; 2] = ["tcp", "tls"];

/// Refuses an endpoint that is not `tcp|tls/<host>:<port>[?...][#...]`, before zenoh sees it
/// (zenoh's own message for an unknown protocol or a missing port names neither).
pub fn check_endpoint(flag: &'static str, endpoint: &str) -> Result<(), BridgeError> {
    let bad = |reason: String| BridgeError::Endpoint {
        flag,
        endpoint: endpoint.to_string(),
        reason,
    };
    let (proto, rest) = endpoint
        .split_once('/')
        .ok_or_else(|| bad("expected <protocol>/<address>, e.g. tcp/127.0.0.1:7447".into()))?;
    if !PROTOCOLS.contains(&proto) {
        return Err(bad(format!(
            "protocol `{proto}` is not built in (only tcp and tls)"
        )));
    }
    let address = rest.split(['?', '#']).next().unwrap_or("");
    let (host, port) = address
        .rsplit_once(':')
        .ok_or_else(|| bad("expected <host>:<port> after the protocol".into()))?;
    if host.is_empty() {
        return Err(bad("no host before the port".into()));
    }
    port.parse::<u16>()
        .map_err(|_| bad(format!("port `{port}` is not a number 0-65535")))?;
    endpoint
        .parse::<zenoh::config::EndPoint>()
        .map_err(|e| bad(one_line(e)))?;
    Ok(())
}

/// True if the json5 document `doc` sets the key `path` (`a/b/c`).
fn sets(doc: &serde_json::Value, path: &str) -> bool {
    let pointer = format!("/{path}");
    doc.pointer(&pointer).is_some()
}

fn insert(config: &mut zenoh::Config, key: &str, json: &str) -> Result<(), BridgeError> {
    config
        .insert_json5(key, json)
        .map_err(|e| BridgeError::ConfigKey {
            key: key.to_string(),
            reason: one_line(e),
        })
}

/// The endpoints a zenoh endpoints value (a list, or lists per mode) names for `mode`.
fn endpoints_of(json: &str, mode: &str) -> Vec<String> {
    let list = |v: &serde_json::Value| -> Vec<String> {
        v.as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|e| e.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default()
    };
    match serde_json::from_str::<serde_json::Value>(json) {
        Ok(v @ serde_json::Value::Array(_)) => list(&v),
        Ok(serde_json::Value::Object(o)) => o.get(mode).map(list).unwrap_or_default(),
        _ => Vec::new(),
    }
}

/// The zenoh configuration of `cfg` for the bridge of `host`: every endpoint checked, the
/// file read and parsed, the flags applied on top, remote control's TLS and access control
/// last; refuses one that names no endpoint, and remote control on any endpoint but TLS.
pub fn zenoh_config(cfg: &BridgeConfig, host: &str) -> Result<zenoh::Config, BridgeError> {
    for e in &cfg.listen {
        check_endpoint("--listen", e)?;
    }
    for e in &cfg.connect {
        check_endpoint("--connect", e)?;
    }
    let (mut config, doc) = match &cfg.config_file {
        Some(path) => {
            let shown = path.display().to_string();
            let text = std::fs::read_to_string(path).map_err(|e| BridgeError::ConfigRead {
                path: shown.clone(),
                reason: e.to_string(),
            })?;
            let invalid = |reason: String| BridgeError::ConfigInvalid {
                path: shown.clone(),
                reason: one_line(reason),
            };
            let doc: serde_json::Value =
                json5::from_str(&text).map_err(|e| invalid(e.to_string()))?;
            let config = zenoh::Config::from_json5(&text).map_err(|e| invalid(e.to_string()))?;
            (config, doc)
        }
        None => (zenoh::Config::default(), serde_json::Value::Null),
    };
    // armloop's defaults, where the file says nothing: no traffic but to the endpoints named
    // (zenoh's own defaults scout by UDP multicast and listen on every interface).
    for (key, value) in [
        ("scouting/multicast/enabled", "false"),
        ("scouting/gossip/enabled", "false"),
        ("listen/endpoints", "[]"),
        ("mode", "\"peer\""),
    ] {
        if !sets(&doc, key) {
            insert(&mut config, key, value)?;
        }
    }
    let list = |v: &[String]| serde_json::Value::from(v.to_vec()).to_string();
    if !cfg.listen.is_empty() {
        insert(&mut config, "listen/endpoints", &list(&cfg.listen))?;
    }
    if !cfg.connect.is_empty() {
        insert(&mut config, "connect/endpoints", &list(&cfg.connect))?;
    }
    if let Some(mode) = cfg.mode {
        insert(&mut config, "mode", &format!("\"{}\"", mode.as_str()))?;
    }
    let mode = config
        .get_json("mode")
        .ok()
        .and_then(|m| serde_json::from_str::<String>(&m).ok())
        .unwrap_or_else(|| "peer".to_string());
    let get = |key: &str| config.get_json(key).unwrap_or_default();
    let mut endpoints = endpoints_of(&get("listen/endpoints"), &mode);
    endpoints.extend(endpoints_of(&get("connect/endpoints"), &mode));
    if endpoints.is_empty() {
        return Err(BridgeError::NoEndpoint);
    }
    if let Some(rc) = &cfg.remote_control {
        if sets(&doc, "access_control") {
            return Err(BridgeError::RemoteAclInFile);
        }
        super::remote::check(rc, cfg.tls.as_ref(), &endpoints)?;
        super::remote::apply(&mut config, rc, host)?;
    }
    if let Some(t) = &cfg.tls {
        let tls = |e: crate::fleet::FleetError| BridgeError::Tls(e.to_string());
        t.check().map_err(tls)?;
        t.apply(&mut config).map_err(tls)?;
    }
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(listen: &[&str], connect: &[&str]) -> BridgeConfig {
        BridgeConfig {
            listen: listen.iter().map(|s| s.to_string()).collect(),
            connect: connect.iter().map(|s| s.to_string()).collect(),
            ..BridgeConfig::default()
        }
    }

    fn get(c: &zenoh::Config, key: &str) -> serde_json::Value {
        serde_json::from_str(&c.get_json(key).unwrap()).unwrap()
    }

    #[test]
    fn scouting_is_off_and_only_named_endpoints_are_used() {
        let c = zenoh_config(&with(&["tcp/127.0.0.1:7447"], &[]), "h").unwrap();
        assert_eq!(get(&c, "scouting/multicast/enabled"), false);
        assert_eq!(get(&c, "scouting/gossip/enabled"), false);
        assert_eq!(get(&c, "mode"), "peer");
        assert_eq!(
            get(&c, "listen/endpoints"),
            serde_json::json!(["tcp/127.0.0.1:7447"])
        );
        assert!(matches!(
            zenoh_config(&with(&[], &[]), "h"),
            Err(BridgeError::NoEndpoint)
        ));
    }

    #[test]
    fn remote_control_is_refused_on_anything_but_tls() {
        let mut cfg = with(&["tcp/127.0.0.1:7447"], &[]);
        cfg.remote_control = Some(RemoteControl {
            allow_cn: vec!["op1".into()],
        });
        let e = zenoh_config(&cfg, "h").unwrap_err();
        assert!(matches!(e, BridgeError::RemoteNoTlsFiles), "{e}");
        cfg.tls = Some(TlsFiles {
            ca: "ca.pem".into(),
            cert: "c.pem".into(),
            key: "k.pem".into(),
        });
        let e = zenoh_config(&cfg, "h").unwrap_err();
        assert!(
            matches!(&e, BridgeError::RemoteNeedsTls { endpoint } if endpoint == "tcp/127.0.0.1:7447"),
            "{e}"
        );
        // A TLS listener but a plain TCP connection: refused all the same.
        cfg.listen = vec!["tls/127.0.0.1:7447".into()];
        cfg.connect = vec!["tcp/10.0.0.9:7447".into()];
        let e = zenoh_config(&cfg, "h").unwrap_err();
        assert!(matches!(e, BridgeError::RemoteNeedsTls { .. }), "{e}");
        cfg.connect.clear();
        cfg.remote_control = Some(RemoteControl { allow_cn: vec![] });
        let e = zenoh_config(&cfg, "h").unwrap_err();
        assert!(matches!(e, BridgeError::RemoteNobodyAllowed), "{e}");
    }

    #[test]
    fn bad_endpoints_are_refused_by_name() {
        for bad in [
            "127.0.0.1:7447",
            "udp/127.0.0.1:7447",
            "tcp/127.0.0.1",
            "tcp/127.0.0.1:99999",
            "tcp/:7447",
        ] {
            let e = zenoh_config(&with(&[bad], &[]), "h").unwrap_err();
            assert!(
                matches!(
                    e,
                    BridgeError::Endpoint {
                        flag: "--listen",
                        ..
                    }
                ),
                "{bad}: {e}"
            );
            assert!(e.to_string().contains(bad), "{e}");
        }
        assert!(check_endpoint("--connect", "tls/[::1]:7447").is_ok());
        assert!(check_endpoint("--connect", "tcp/localhost:7447#iface=lo").is_ok());
    }

    #[test]
    fn the_file_is_under_the_flags_and_over_armloops_defaults() {
        let dir = std::env::temp_dir().join(format!("armloop-bridge-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("z.json5");
        std::fs::write(
            &file,
            "{ mode: 'client', connect: { endpoints: ['tcp/127.0.0.1:7000'] },\n\
             scouting: { gossip: { enabled: true } } // a comment\n}",
        )
        .unwrap();
        let mut cfg = with(&[], &[]);
        cfg.config_file = Some(file.clone());
        let c = zenoh_config(&cfg, "h").unwrap();
        assert_eq!(get(&c, "mode"), "client");
        assert_eq!(
            get(&c, "scouting/gossip/enabled"),
            true,
            "the file's choice"
        );
        assert_eq!(
            get(&c, "scouting/multicast/enabled"),
            false,
            "armloop's default"
        );
        cfg.mode = Some(Mode::Peer);
        cfg.connect = vec!["tcp/127.0.0.1:7001".into()];
        let c = zenoh_config(&cfg, "h").unwrap();
        assert_eq!(get(&c, "mode"), "peer", "the flag wins");
        assert_eq!(
            get(&c, "connect/endpoints"),
            serde_json::json!(["tcp/127.0.0.1:7001"])
        );

        std::fs::write(&file, "{ mode: ").unwrap();
        let e = zenoh_config(&cfg, "h").unwrap_err();
        assert!(matches!(e, BridgeError::ConfigInvalid { .. }), "{e}");
        cfg.config_file = Some(dir.join("absent.json5"));
        let e = zenoh_config(&cfg, "h").unwrap_err();
        assert!(matches!(e, BridgeError::ConfigRead { .. }), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
