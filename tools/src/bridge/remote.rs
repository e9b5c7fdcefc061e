//! Remote control through the bridge, off by default (README, Across machines): its settings
//! (`--remote-control`, `--allow-cn`, the TLS files), the checks that refuse it on anything but
//! TLS, the zenoh access control written from them, the key of a request
//! (`armloop/<host>/<arm>/control/<cn>`) and the JSON of a request and its answer.
//!
//! Who may do what, enforced by zenoh itself (its mutual TLS and its access control) before a
//! request reaches armloop's code: every link is TLS and each side proves a certificate the
//! configured CA signed; any such peer may watch (subscribe to `armloop/**`); only a peer whose
//! certificate's common name is in `--allow-cn` may send a request, and only on the key that
//! ends with its own common name. So the last chunk of a request's key is an authenticated
//! name, which the bridge passes to the controller as the request's origin and the controller
//! logs as a `remote_request` event.

use super::encoding::{host_name_ok, validate_arm, validate_host, NameError, JSON_VERSION, ROOT};
use super::error::BridgeError;
use crate::fleet::TlsFiles;
use serde::{Deserialize, Serialize};

/// The chunk before the requester's name in a request's key.
pub const CONTROL: &str = "control";

/// What `--remote-control` asked (the TLS files are the bridge's own, `BridgeConfig::tls`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RemoteControl {
    /// `--allow-cn NAME`: certificate common names that may send requests.
    pub allow_cn: Vec<String>,
}

/// `armloop/<host>/<arm>/control/<cn>`: the key a requester with certificate name `cn` asks on.
pub fn control_key(host: &str, arm: &str, cn: &str) -> Result<String, NameError> {
    validate_host(host)?;
    validate_arm(arm)?;
    if !host_name_ok(cn) {
        return Err(NameError::CommonName {
            name: cn.to_string(),
        });
    }
    Ok(format!("{ROOT}/{host}/{arm}/{CONTROL}/{cn}"))
}

/// The requester's name: the last chunk of a request key under `armloop/<host>/<arm>/control/`.
pub fn requester(key: &str) -> Option<&str> {
    let (rest, cn) = key.rsplit_once('/')?;
    (rest.ends_with(&format!("/{CONTROL}")) && host_name_ok(cn)).then_some(cn)
}

/// A request sent by `armloop ctl --zenoh` (JSON, version [`JSON_VERSION`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireRequest {
    pub version: u32,
    /// status, start, hold, stop or rearm.
    pub request: String,
    /// `start`: a built-in scenario's name (a file on the arm's host is not named from afar).
    #[serde(default)]
    pub trajectory: Option<String>,
    /// `start`: the law's built-in scenario.
    #[serde(default)]
    pub law: Option<String>,
    /// What the requester says of itself (`user@host`), logged beside its certificate's name.
    #[serde(default)]
    pub from: String,
}

/// The answer to a [`WireRequest`] (JSON), the controller's own answer or the bridge's refusal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireAnswer {
    pub version: u32,
    pub accepted: bool,
    pub state: String,
    pub fault: String,
    pub message: String,
}

impl WireAnswer {
    /// The bridge's own refusal (the request never reached the controller).
    pub fn refused(message: String) -> Self {
        Self {
            version: JSON_VERSION,
            accepted: false,
            state: String::new(),
            fault: String::new(),
            message,
        }
    }
}

/// Refuses remote control on anything but TLS: the TLS files given, every endpoint (flags and
/// file) `tls/`, at least one name allowed, each a valid key chunk.
pub fn check(
    rc: &RemoteControl,
    tls: Option<&TlsFiles>,
    endpoints: &[String],
) -> Result<(), BridgeError> {
    if tls.is_none() {
        return Err(BridgeError::RemoteNoTlsFiles);
    }
    if let Some(e) = endpoints.iter().find(|e| !e.starts_with("tls/")) {
        return Err(BridgeError::RemoteNeedsTls {
            endpoint: e.clone(),
        });
    }
    if rc.allow_cn.is_empty() {
        return Err(BridgeError::RemoteNobodyAllowed);
    }
    if let Some(cn) = rc.allow_cn.iter().find(|c| !host_name_ok(c)) {
        return Err(BridgeError::RemoteBadName { name: cn.clone() });
    }
    Ok(())
}

/// The zenoh access control of remote control on host `host` (see the module's words): deny
/// by default; any TLS peer watches; each allowed name asks on its own key only.
pub fn access_control(rc: &RemoteControl, host: &str) -> serde_json::Value {
    use serde_json::json;
    let mut rules = vec![json!({
        "id": "watch",
        "permission": "allow",
        "flows": ["ingress", "egress"],
        "messages": ["put", "delete", "declare_subscriber"],
        "key_exprs": [format!("{ROOT}/**")],
    })];
    let mut subjects = vec![json!({ "id": "tls-peer", "link_protocols": ["tls"] })];
    let mut policies = vec![json!({ "rules": ["watch"], "subjects": ["tls-peer"] })];
    for (i, cn) in rc.allow_cn.iter().enumerate() {
        let own = format!("{ROOT}/{host}/*/{CONTROL}/{cn}");
        rules.push(json!({
            "id": format!("ask-in-{i}"),
            "permission": "allow",
            "flows": ["ingress"],
            "messages": ["query"],
            "key_exprs": [own],
        }));
        rules.push(json!({
            "id": format!("ask-out-{i}"),
            "permission": "allow",
            "flows": ["egress"],
            "messages": ["reply", "declare_queryable"],
            "key_exprs": [own],
        }));
        subjects.push(json!({ "id": format!("operator-{i}"), "cert_common_names": [cn], "link_protocols": ["tls"] }));
        policies.push(json!({
            "rules": [format!("ask-in-{i}"), format!("ask-out-{i}")],
            "subjects": [format!("operator-{i}")],
        }));
    }
    json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    })
}

/// Writes remote control's access control into `config`.
pub fn apply(
    config: &mut zenoh::Config,
    rc: &RemoteControl,
    host: &str,
) -> Result<(), BridgeError> {
    let acl = access_control(rc, host).to_string();
    config
        .insert_json5("access_control", &acl)
        .map_err(|e| BridgeError::ConfigKey {
            key: "access_control".to_string(),
            reason: super::error::one_line(e),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_key_names_its_requester_last() {
        let k = control_key("hosta", "arm1", "operator1").unwrap();
        assert_eq!(k, "armloop/hosta/arm1/control/operator1");
        assert_eq!(requester(&k), Some("operator1"));
        assert_eq!(requester("armloop/hosta/arm1/status"), None);
        assert_eq!(
            control_key("hosta", "arm1", "a*b"),
            Err(NameError::CommonName {
                name: "a*b".to_string()
            })
        );
        assert!(control_key("hosta", "arm1", "").is_err());
    }

    #[test]
    fn only_allowed_names_ask_and_only_on_their_own_key() {
        let rc = RemoteControl {
            allow_cn: vec!["op1".into()],
        };
        let acl = access_control(&rc, "hosta");
        assert_eq!(acl["default_permission"], "deny");
        let rules = acl["rules"].as_array().unwrap();
        let asking: Vec<&serde_json::Value> = rules
            .iter()
            .filter(|r| {
                r["messages"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|m| m == "query")
            })
            .collect();
        assert_eq!(asking.len(), 1, "{acl}");
        assert_eq!(asking[0]["key_exprs"][0], "armloop/hosta/*/control/op1");
        // The rule that lets it ask is bound to the subject of that name only.
        let policy = acl["policies"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["rules"][0] == asking[0]["id"])
            .unwrap();
        let subject = acl["subjects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["id"] == policy["subjects"][0])
            .unwrap();
        assert_eq!(subject["cert_common_names"][0], "op1");
        // zenoh reads it.
        let mut c = zenoh::Config::default();
        c.insert_json5("access_control", &acl.to_string()).unwrap();
    }
}
