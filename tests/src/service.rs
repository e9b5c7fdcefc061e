//! Service-mode arms in integration tests: a guard that takes an arm down however the test
//! ends, `armloop ctl` and its state, and an observer of the arm's own truth (the plant's
//! sensor frames) and events. One copy for every service-mode test.

use crate::{armloop, kill};
use ipc_types::iceoryx2::node::Node;
use ipc_types::iceoryx2::port::subscriber::Subscriber;
use ipc_types::iceoryx2::prelude::ipc;
use ipc_types::{create_node, open_service, EventFrame, SensorFrame};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Generous: a state change takes a cycle plus the approach (~1 s); the host may stall.
pub const STATE_TIMEOUT: Duration = Duration::from_secs(30);

/// Takes arm `arm` down when dropped (`armloop down`), then SIGKILLs whatever its pid files
/// in `run_dir` still name, so a failed test leaves no daemon behind.
pub struct ArmUp {
    pub arm: String,
    pub run_dir: PathBuf,
}

impl ArmUp {
    /// The guard of `arm`, whose daemons write their pid files into `run_dir`.
    pub fn new(arm: &str, run_dir: impl Into<PathBuf>) -> Self {
        Self {
            arm: arm.to_string(),
            run_dir: run_dir.into(),
        }
    }
}

impl Drop for ArmUp {
    fn drop(&mut self) {
        let _ = armloop(&["down", &self.arm]);
        for name in ["controller", "plant-emulator", "hw-driver"] {
            let file = self.run_dir.join(format!("{name}.pid"));
            if let Ok(pid) = std::fs::read_to_string(file) {
                if let Ok(pid) = pid.trim().parse::<u32>() {
                    kill(pid, libc::SIGKILL);
                }
            }
        }
    }
}

/// stdout then stderr of a finished command, as text.
pub fn output_text(out: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// `armloop ctl ARM args...`: (exit code, its output trimmed).
pub fn ctl(arm: &str, args: &[&str]) -> (i32, String) {
    let mut all = vec!["ctl", arm];
    all.extend_from_slice(args);
    let out = armloop(&all);
    (
        out.status.code().unwrap_or(-1),
        output_text(&out).trim().to_string(),
    )
}

/// (state, fault) from the `[state S, fault F]` of `armloop ctl ARM status` (fault empty when
/// there is none).
pub fn state(arm: &str) -> (String, String) {
    let (code, line) = ctl(arm, &["status"]);
    assert_eq!(code, 0, "status of {arm} failed: {line}");
    let inner = line
        .rsplit_once("[state ")
        .map(|(_, s)| s.trim_end_matches(']').to_string())
        .unwrap_or_default();
    let mut parts = inner.splitn(2, ", fault ");
    let state = parts.next().unwrap_or("");
    (
        state.split(',').next().unwrap_or("").to_string(),
        parts.next().unwrap_or("").to_string(),
    )
}

/// Waits until `arm`'s controller reports state `want`; its (state, fault).
pub fn wait_state(arm: &str, want: &str) -> (String, String) {
    let start = Instant::now();
    loop {
        let s = state(arm);
        if s.0 == want {
            return s;
        }
        assert!(
            start.elapsed() < STATE_TIMEOUT,
            "{arm} stayed {s:?}, expected {want}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// An observer of one arm's channels: its sensor frames (the plant's truth) and its events
/// (subscriber only, like any monitor).
pub struct ArmObserver {
    sensors: Subscriber<ipc::Service, SensorFrame, ()>,
    events: Subscriber<ipc::Service, EventFrame, ()>,
    seen: Vec<(String, String, String)>,
    _node: Node<ipc::Service>,
}

impl ArmObserver {
    /// Subscribes to `arm`'s sensor and events channels.
    pub fn open(arm: &str) -> Self {
        let node = create_node("test-observer", arm).expect("node");
        let sensors = open_service::<SensorFrame>(&node, arm)
            .expect("sensor service")
            .subscriber_builder()
            .create()
            .expect("sensor subscriber");
        let events = open_service::<EventFrame>(&node, arm)
            .expect("events service")
            .subscriber_builder()
            .create()
            .expect("events subscriber");
        Self {
            sensors,
            events,
            seen: Vec::new(),
            _node: node,
        }
    }

    /// A sensor frame published after this call (so it shows the drive's state now).
    pub fn now(&mut self) -> SensorFrame {
        while let Ok(Some(_)) = self.sensors.receive() {}
        let start = Instant::now();
        loop {
            if let Ok(Some(s)) = self.sensors.receive() {
                return *s.payload();
            }
            assert!(
                start.elapsed() < STATE_TIMEOUT,
                "the plant publishes nothing"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Waits until the drive's state bits satisfy `ok` (the plant's own truth).
    pub fn wait_drive(&mut self, what: &str, ok: impl Fn(u32) -> bool) -> SensorFrame {
        let start = Instant::now();
        loop {
            let f = self.now();
            if ok(f.status) {
                return f;
            }
            assert!(
                start.elapsed() < STATE_TIMEOUT,
                "the plant's drive never became {what}: status bits {:#x}",
                f.status
            );
        }
    }

    /// Every event received so far: (source, kind, reason).
    pub fn events(&mut self) -> &[(String, String, String)] {
        while let Ok(Some(e)) = self.events.receive() {
            let f = e.payload();
            f.validate().expect("a valid event frame");
            self.seen.push((
                f.source.or_empty().to_string(),
                f.kind.or_empty().to_string(),
                f.reason.or_empty().to_string(),
            ));
        }
        &self.seen
    }

    /// True once an event of `source` and `kind` whose reason contains `reason_has` came.
    pub fn saw(&mut self, source: &str, kind: &str, reason_has: &str) -> bool {
        self.events()
            .iter()
            .any(|(s, k, r)| s == source && k == kind && r.contains(reason_has))
    }
}
