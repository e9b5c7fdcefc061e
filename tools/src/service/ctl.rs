//! `armloop ctl ARM <request> [args]`: one request to `hil/<arm>/control`, its answer printed;
//! the exit code is non-zero for a refused request.

use crate::error::ToolError;
use ipc_types::iceoryx2::node::Node;
use ipc_types::iceoryx2::port::client::Client;
use ipc_types::iceoryx2::prelude::ipc;
use ipc_types::{
    create_node, open_control, ControlRequest, ControlResponse, RequestKind, ServiceState, Text,
};
use std::time::{Duration, Instant};

/// How long a request waits for its answer. The controller answers within its poll period
/// plus one cycle; a `start` also builds and checks the trajectory (a few ms to ~100 ms).
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(5);

/// The answer, decoded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Answer {
    pub accepted: bool,
    pub state: String,
    pub fault: String,
    pub message: String,
}

impl Answer {
    /// One line for a person.
    pub fn render(&self, request: &str) -> String {
        format!(
            "{request}: {}: {} [state {}{}]",
            if self.accepted { "done" } else { "refused" },
            self.message,
            self.state,
            if self.fault.is_empty() {
                String::new()
            } else {
                format!(", fault {}", self.fault)
            }
        )
    }
}

/// The request `request` (with `trajectory` and `law` for `start`) from `origin` (empty for a
/// tool on this host): its name checked, its arguments checked to fit the frame.
pub fn build_request(
    request: &str,
    trajectory: Option<String>,
    law: Option<String>,
    origin: &str,
) -> Result<ControlRequest, ToolError> {
    let kind = RequestKind::parse(request).ok_or_else(|| ToolError::BadFlag {
        flag: "REQUEST",
        reason: format!("`{request}` is not a request: use status, start, hold, stop or rearm"),
    })?;
    if kind == RequestKind::Start && trajectory.is_none() {
        return Err(ToolError::BadFlag {
            flag: "TRAJECTORY",
            reason: "start needs a trajectory: a built-in scenario's name or a scenario file"
                .to_string(),
        });
    }
    let mut r = ControlRequest::new(kind);
    r.header.sequence = 1;
    r.header.sender_pid = std::process::id();
    let fits = |what: &'static str, s: &str, max: usize| {
        if s.len() < max {
            Ok(())
        } else {
            Err(ToolError::BadFlag {
                flag: what,
                reason: format!(
                    "`{s}` is {} bytes; a request carries at most {}",
                    s.len(),
                    max - 1
                ),
            })
        }
    };
    if let Some(t) = trajectory {
        fits("TRAJECTORY", &t, ipc_types::ARG_BYTES)?;
        r.trajectory = Text::new(&t);
    }
    if let Some(l) = law {
        fits("--law", &l, ipc_types::ARG_BYTES)?;
        r.law = Text::new(&l);
    }
    // An origin is cut to fit rather than refused: it names the asker in the event log.
    r.origin = Text::new(origin);
    Ok(r)
}

/// A client of one arm's `hil/<arm>/control`.
pub struct ControlClient {
    arm: String,
    client: Client<ipc::Service, ControlRequest, (), ControlResponse, ()>,
    _node: Node<ipc::Service>,
}

impl ControlClient {
    /// Opens `arm`'s control service as a client, on a node of `role`.
    pub fn open_as(role: &str, arm: &str) -> Result<Self, ToolError> {
        let node = create_node(role, arm)?;
        let service = open_control(&node, arm, false)?;
        let client = service
            .client_builder()
            .create()
            .map_err(|e| ctl_error(arm, format!("cannot create a client: {e:?}")))?;
        Ok(Self {
            arm: arm.to_string(),
            client,
            _node: node,
        })
    }

    /// Sends `r` and waits up to [`ANSWER_TIMEOUT`] for its answer.
    pub fn ask(&self, r: ControlRequest) -> Result<Answer, ToolError> {
        let arm = self.arm.as_str();
        let pending = self
            .client
            .send_copy(r)
            .map_err(|e| ctl_error(arm, format!("cannot send the request: {e:?}")))?;
        let start = Instant::now();
        loop {
            match pending.receive() {
                Ok(Some(resp)) => return decode(arm, resp.payload()),
                Ok(None) => {}
                Err(e) => return Err(ctl_error(arm, format!("no answer: {e:?}"))),
            }
            if start.elapsed() > ANSWER_TIMEOUT {
                return Err(ctl_error(
                    arm,
                    format!(
                        "no answer within {} s ({} server(s) connected)",
                        ANSWER_TIMEOUT.as_secs(),
                        pending.number_of_server_connections()
                    ),
                ));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// Sends `request` (with `trajectory` and `law` for `start`) to `arm`'s controller.
pub fn request(
    arm: &str,
    request: &str,
    trajectory: Option<&str>,
    law: Option<&str>,
) -> Result<Answer, ToolError> {
    // The daemon's working directory is not ours: a file is sent by its absolute path.
    let absolute = |s: &str| {
        std::fs::canonicalize(s)
            .ok()
            .filter(|p| p.is_file())
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| s.to_string())
    };
    let r = build_request(request, trajectory.map(absolute), law.map(absolute), "")?;
    ControlClient::open_as("armloop-ctl", arm)?.ask(r)
}

fn decode(arm: &str, r: &ControlResponse) -> Result<Answer, ToolError> {
    let state = r
        .validate()
        .map_err(|e| ctl_error(arm, format!("malformed answer: {e}")))?;
    Ok(Answer {
        accepted: r.accepted == 1,
        state: ServiceState::as_str(state).to_string(),
        fault: r.fault.or_empty().to_string(),
        message: r.message.or_empty().to_string(),
    })
}

fn ctl_error(arm: &str, reason: String) -> ToolError {
    ToolError::Control {
        service: ipc_types::control_service_name(arm),
        reason,
    }
}

/// `armloop ctl`: prints the answer; exit 0 done, 1 refused, 2 no answer.
pub fn command(
    arm: &str,
    req: &str,
    trajectory: Option<&str>,
    law: Option<&str>,
) -> std::process::ExitCode {
    match request(arm, req, trajectory, law) {
        Ok(a) if a.accepted => {
            println!("{}", a.render(req));
            std::process::ExitCode::SUCCESS
        }
        Ok(a) => {
            eprintln!("{}", a.render(req));
            std::process::ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("armloop ctl: {e}");
            std::process::ExitCode::from(2)
        }
    }
}
