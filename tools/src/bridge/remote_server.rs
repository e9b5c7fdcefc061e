//! One arm's remote-control server in the bridge (only with `--remote-control`): a zenoh
//! queryable on `armloop/<host>/<arm>/control/*` whose requests zenoh's access control has
//! already admitted (`super::remote`), each passed to the arm's controller through
//! `hil/<arm>/control` with its origin (the requester's certificate name), so the controller
//! logs it as a `remote_request` event before it answers; the controller's answer, or the
//! bridge's refusal of a malformed request, goes back as JSON.
//!
//! The queryable's requests wait in zenoh's channel until the bridge's loop serves them
//! (`serve`, between two pumps), so iceoryx2's client is only ever used from that loop.

use super::encoding::{decode_json, encode_json, JSON_VERSION, ROOT};
use super::remote::{requester, WireAnswer, WireRequest, CONTROL};
use crate::service::ctl::{build_request, ControlClient};
use zenoh::handlers::FifoChannelHandler;
use zenoh::query::{Query, Queryable};
use zenoh::{Session, Wait};

/// One arm's server.
pub struct RemoteServer {
    arm: String,
    queryable: Queryable<FifoChannelHandler<Query>>,
    client: ControlClient,
}

impl RemoteServer {
    /// Opens `arm`'s control service as a client and declares its queryable; an arm without a
    /// service-mode controller (a batch run) has no control service and is refused.
    pub fn open(session: &Session, host: &str, arm: &str, role: &str) -> Result<Self, String> {
        let client = ControlClient::open_as(role, arm).map_err(|e| e.to_string())?;
        let key = format!("{ROOT}/{host}/{arm}/{CONTROL}/*");
        let queryable = session
            .declare_queryable(key.clone())
            .wait()
            .map_err(|e| format!("cannot declare the zenoh queryable {key}: {e}"))?;
        Ok(Self {
            arm: arm.to_string(),
            queryable,
            client,
        })
    }

    /// Answers every request waiting; each is said on stderr (the journal under systemd).
    pub fn serve(&mut self) {
        while let Ok(Some(q)) = self.queryable.try_recv() {
            let answer = self.handle(&q).unwrap_or_else(WireAnswer::refused);
            eprintln!(
                "armloop bridge: remote request on arm {} ({}): {} {}",
                self.arm,
                q.key_expr(),
                if answer.accepted { "done:" } else { "refused:" },
                answer.message
            );
            // A requester gone before its answer is not the bridge's fault.
            let _ = q.reply(q.key_expr().clone(), encode_json(&answer)).wait();
        }
    }

    fn handle(&self, q: &Query) -> Result<WireAnswer, String> {
        let key = q.key_expr().as_str();
        let cn = requester(key).ok_or_else(|| format!("`{key}` names no requester"))?;
        let payload = q
            .payload()
            .ok_or("a request carries a JSON document (README, Across machines)")?;
        let req: WireRequest =
            decode_json("request", &payload.to_bytes()).map_err(|e| e.to_string())?;
        // A file named from another host would be read on this one as the controller's user.
        if let Some(arg) = [&req.trajectory, &req.law]
            .into_iter()
            .flatten()
            .find(|a| a.contains('/') || a.ends_with(".toml"))
        {
            return Err(format!(
                "a remote start names a built-in scenario, not a file: `{arg}`"
            ));
        }
        let origin = if req.from.is_empty() {
            format!("cn={cn} via zenoh")
        } else {
            format!("cn={cn} via zenoh (says {})", req.from)
        };
        let r = build_request(&req.request, req.trajectory, req.law, &origin)
            .map_err(|e| e.to_string())?;
        let a = self.client.ask(r).map_err(|e| e.to_string())?;
        Ok(WireAnswer {
            version: JSON_VERSION,
            accepted: a.accepted,
            state: a.state,
            fault: a.fault,
            message: a.message,
        })
    }
}
