//! What the monitor tests share: a service-mode arm (`armloop up`, stopped however the test
//! ends), `armloop ctl`, an observer that reads the arm's own channels (telemetry, status, the
//! plant's sensor frames), and `armloop monitor` running in a real pseudo-terminal whose
//! output is parsed by a terminal emulator (`vt100`) into the screen a person would see.

#![allow(dead_code)]

use armloop_tests::service::{output_text, ArmUp};
use armloop_tests::{armloop, bin, binaries, scratch, tolerant_of_host_stalls};
use ipc_types::iceoryx2::port::subscriber::Subscriber;
use ipc_types::iceoryx2::prelude::ipc;
use ipc_types::{create_node, open_service, SensorFrame, StatusFrame, TelemetryFrame};
use std::io::{Read, Write};
use std::os::fd::{FromRawFd, RawFd};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub const ARM: &str = "arm0";
/// Generous: a state change takes a cycle plus the approach (~1 s); the host may stall; the
/// monitor redraws every 100 ms.
pub const TIMEOUT: Duration = Duration::from_secs(30);
/// The pseudo-terminal's size.
pub const ROWS: u16 = 40;
pub const COLS: u16 = 140;

/// `armloop up` of the default scenario, tolerant of this host's stalls (a stall must not
/// latch a fault the test did not ask for), in a scratch folder named `name`.
pub fn up(name: &str) -> ArmUp {
    let dir = scratch(name);
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.toml"),
    )
    .expect("default.toml");
    let sc = dir.join("service.toml");
    std::fs::write(&sc, tolerant_of_host_stalls(&text, false)).expect("write scenario");
    let run = dir.join("run");
    let out = armloop(&[
        "up",
        "--scenario",
        sc.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    let guard = ArmUp::new(ARM, run);
    assert!(
        out.status.success(),
        "armloop up failed: {}",
        output_text(&out)
    );
    guard
}

/// `armloop ctl ARM args...`, which must be done.
pub fn ctl(args: &[&str]) -> String {
    let mut all = vec!["ctl", ARM];
    all.extend_from_slice(args);
    let out = armloop(&all);
    let text = output_text(&out);
    assert!(out.status.success(), "armloop ctl {args:?} failed: {text}");
    text
}

/// The test's own view of the arm's channels.
pub struct Observer {
    pub telemetry: Subscriber<ipc::Service, TelemetryFrame, ()>,
    pub status: Subscriber<ipc::Service, StatusFrame, ()>,
    pub sensors: Subscriber<ipc::Service, SensorFrame, ()>,
    _node: ipc_types::iceoryx2::node::Node<ipc::Service>,
}

/// Waits (polling every ms) for the newest frame a subscriber receives after this call.
macro_rules! newest_after_now {
    ($sub:expr, $what:expr) => {{
        while let Ok(Some(_)) = $sub.receive() {}
        let start = Instant::now();
        loop {
            if let Ok(Some(s)) = $sub.receive() {
                let mut f = *s.payload();
                drop(s);
                while let Ok(Some(s)) = $sub.receive() {
                    f = *s.payload();
                }
                break f;
            }
            assert!(
                start.elapsed() < TIMEOUT,
                "no {} frame within {TIMEOUT:?}",
                $what
            );
            std::thread::sleep(Duration::from_millis(1));
        }
    }};
}

impl Observer {
    pub fn open() -> Self {
        let node = create_node("test-observer", ARM).expect("node");
        let telemetry = open_service::<TelemetryFrame>(&node, ARM)
            .expect("telemetry service")
            .subscriber_builder()
            .create()
            .expect("telemetry subscriber");
        let status = open_service::<StatusFrame>(&node, ARM)
            .expect("status service")
            .subscriber_builder()
            .create()
            .expect("status subscriber");
        let sensors = open_service::<SensorFrame>(&node, ARM)
            .expect("sensor service")
            .subscriber_builder()
            .create()
            .expect("sensor subscriber");
        Self {
            telemetry,
            status,
            sensors,
            _node: node,
        }
    }

    /// A telemetry frame published after this call.
    pub fn telemetry_now(&mut self) -> TelemetryFrame {
        newest_after_now!(self.telemetry, "telemetry")
    }

    /// A status frame published after this call (5 Hz).
    pub fn status_now(&mut self) -> StatusFrame {
        let f: StatusFrame = newest_after_now!(self.status, "status");
        f.validate().expect("a valid status frame");
        f
    }

    /// A sensor frame published after this call: the plant's own truth.
    pub fn sensor_now(&mut self) -> SensorFrame {
        newest_after_now!(self.sensors, "sensor")
    }

    /// The controller's state name, from a fresh status frame.
    pub fn state(&mut self) -> String {
        let f = self.status_now();
        ipc_types::ServiceState::from_raw(f.state)
            .map(|s| s.as_str().to_string())
            .unwrap_or_default()
    }

    /// Waits until the controller reports `want`.
    pub fn wait_state(&mut self, want: &str) {
        let start = Instant::now();
        loop {
            let s = self.state();
            if s == want {
                return;
            }
            assert!(
                start.elapsed() < TIMEOUT,
                "state stayed {s}, expected {want}"
            );
        }
    }
}

/// `armloop monitor ARGS` in a pseudo-terminal of ROWS × COLS, TERM=xterm-256color.
pub struct PtyMonitor {
    pub child: Child,
    master: std::fs::File,
    slave: RawFd,
    screen: Arc<Mutex<vt100::Parser>>,
    raw: Arc<Mutex<Vec<u8>>>,
}

fn check(rc: libc::c_int, what: &str) {
    assert!(
        rc >= 0,
        "{what} failed: {}",
        std::io::Error::last_os_error()
    );
}

impl PtyMonitor {
    pub fn spawn(args: &[&str]) -> Self {
        let (mut master, mut slave) = (0, 0);
        // SAFETY: openpty writes two descriptors into the ints we own; no name, no termios.
        check(
            unsafe {
                libc::openpty(
                    &mut master,
                    &mut slave,
                    std::ptr::null_mut(),
                    std::ptr::null(),
                    std::ptr::null(),
                )
            },
            "openpty",
        );
        let ws = libc::winsize {
            ws_row: ROWS,
            ws_col: COLS,
            ws_xpixel: 0,
            ws_ypixel: 0,
        };
        // SAFETY: TIOCSWINSZ reads one winsize from the pointer we pass.
        check(
            unsafe { libc::ioctl(slave, libc::TIOCSWINSZ, &ws) },
            "TIOCSWINSZ",
        );
        let stdio = || {
            // SAFETY: dup of our open slave descriptor; the Stdio owns the copy.
            let fd = unsafe { libc::dup(slave) };
            check(fd, "dup");
            unsafe { Stdio::from_raw_fd(fd) }
        };
        let mut cmd = Command::new(bin("armloop"));
        cmd.arg("monitor")
            .args(args)
            .env("TERM", "xterm-256color")
            .env("ARMLOOP_BIN_DIR", binaries())
            .stdin(stdio())
            .stdout(stdio())
            .stderr(stdio());
        // SAFETY: only async-signal-safe calls between fork and exec: a new session whose
        // controlling terminal is the pty (stdin is its slave).
        unsafe {
            cmd.pre_exec(|| {
                if libc::setsid() < 0 || libc::ioctl(0, libc::TIOCSCTTY, 0) < 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = cmd.spawn().expect("cannot start armloop monitor");
        let screen = Arc::new(Mutex::new(vt100::Parser::new(
            ROWS.try_into().unwrap(),
            COLS.try_into().unwrap(),
            0,
        )));
        let raw = Arc::new(Mutex::new(Vec::new()));
        // SAFETY: dup of our master descriptor, owned by the reader's File.
        let reader_fd = unsafe { libc::dup(master) };
        check(reader_fd, "dup");
        let mut reader = unsafe { std::fs::File::from_raw_fd(reader_fd) };
        let (s, r) = (screen.clone(), raw.clone());
        std::thread::spawn(move || {
            let mut buf = [0u8; 8192];
            // Ends with EIO once both ends are closed (the test's Drop).
            while let Ok(n) = reader.read(&mut buf) {
                if n == 0 {
                    break;
                }
                s.lock().unwrap().process(&buf[..n]);
                r.lock().unwrap().extend_from_slice(&buf[..n]);
            }
        });
        Self {
            child,
            // SAFETY: the master descriptor from openpty, owned from here on.
            master: unsafe { std::fs::File::from_raw_fd(master) },
            slave,
            screen,
            raw,
        }
    }

    /// The screen now, one string per row.
    pub fn rows(&self) -> Vec<String> {
        self.screen.lock().unwrap().screen().rows(0, COLS).collect()
    }

    /// Everything the monitor wrote so far.
    pub fn output(&self) -> Vec<u8> {
        self.raw.lock().unwrap().clone()
    }

    /// True while the monitor's screen is the alternate one.
    pub fn on_alternate_screen(&self) -> bool {
        self.screen.lock().unwrap().screen().alternate_screen()
    }

    /// Waits until `found` returns Some for the screen; panics with the screen after TIMEOUT.
    pub fn wait_for<T>(&mut self, what: &str, found: impl Fn(&[String]) -> Option<T>) -> T {
        let start = Instant::now();
        loop {
            let rows = self.rows();
            if let Some(t) = found(&rows) {
                return t;
            }
            if let Ok(Some(status)) = self.child.try_wait() {
                panic!(
                    "the monitor ended ({status}) before showing {what}; screen:\n{}",
                    rows.join("\n")
                );
            }
            assert!(
                start.elapsed() < TIMEOUT,
                "the monitor never showed {what} within {TIMEOUT:?}; screen:\n{}",
                rows.join("\n")
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Types `keys`.
    pub fn press(&mut self, keys: &str) {
        self.master
            .write_all(keys.as_bytes())
            .expect("write to the pty");
    }

    /// The slave side's terminal modes now (what the shell finds after the monitor).
    pub fn termios(&self) -> libc::termios {
        // SAFETY: tcgetattr fills the zeroed termios we own from our open slave descriptor.
        unsafe {
            let mut t: libc::termios = std::mem::zeroed();
            check(libc::tcgetattr(self.slave, &mut t), "tcgetattr");
            t
        }
    }

    /// Asserts the terminal is as the monitor found it once it has exited: the alternate
    /// screen left (waiting for the reader thread to see the last bytes, up to TIMEOUT) and raw
    /// mode off (canonical input and echo back on).
    pub fn assert_restored(&self, how: &str) {
        let start = Instant::now();
        while self.on_alternate_screen() {
            let out = self.output();
            assert!(
                start.elapsed() < TIMEOUT,
                "{how}: the monitor left the alternate screen on (raw bytes end {:?})",
                String::from_utf8_lossy(&out[out.len().saturating_sub(200)..])
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        let t = self.termios();
        assert!(
            t.c_lflag & libc::ICANON != 0 && t.c_lflag & libc::ECHO != 0,
            "{how}: raw mode still on after the monitor exited: c_lflag {:#o}",
            t.c_lflag
        );
    }

    /// Waits for the monitor to exit; its exit code.
    pub fn wait_exit(&mut self) -> i32 {
        let start = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().expect("wait for the monitor") {
                return s.code().unwrap_or(-1);
            }
            assert!(
                start.elapsed() < TIMEOUT,
                "the monitor did not exit within {TIMEOUT:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for PtyMonitor {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
        // SAFETY: closes the slave descriptor this struct owns (the master closes with its File).
        unsafe {
            libc::close(self.slave);
        }
    }
}

/// The word after `label` on the first row that has it (`state      running` → `running`).
pub fn word_after(rows: &[String], label: &str) -> Option<String> {
    rows.iter().find_map(|r| {
        let (_, rest) = r.split_once(label)?;
        rest.split_whitespace().next().map(str::to_string)
    })
}

/// The numbers after `label` on the first row that has it.
pub fn numbers_after(rows: &[String], label: &str) -> Vec<f64> {
    rows.iter()
        .find_map(|r| r.split_once(label).map(|(_, rest)| rest.to_string()))
        .map(|rest| {
            rest.split_whitespace()
                .map_while(|w| w.parse::<f64>().ok())
                .collect()
        })
        .unwrap_or_default()
}
