//! Issue 13's systemd contract with the real binaries: the plant and a service-mode
//! controller each get `NOTIFY_SOCKET` (a unix datagram socket this test binds, one per
//! daemon), `WATCHDOG_USEC` and `WATCHDOG_PID` (their own pid, as systemd sets it). Each sends
//! `READY=1` once its channels are open and then `WATCHDOG=1` periodically; while the
//! controller's loop thread alone is stalled (the hidden `--inject-stall-after`) its
//! keep-alives stop, though its service thread still answers `status` (with a cycle count that
//! does not move) and the plant's keep-alives go on; after the stall they resume (the loop,
//! braked or faulted, ticks again), and both send `STOPPING=1` on SIGTERM.

use armloop_tests::{armloop, bin, read_json, scratch, serial, tolerant_of_host_stalls, Daemon};
use std::os::unix::net::UnixDatagram;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const ARM: &str = "sd0";
/// WATCHDOG_USEC given to both daemons: keep-alives every 200 ms.
const WATCHDOG_USEC: u64 = 400_000;
/// No controller keep-alive for this long means the loop is stalled: 7.5 keep-alive intervals,
/// far beyond a host stall (tens of ms) delaying the notifier thread.
const GAP: Duration = Duration::from_millis(1500);
/// The injected stall: long enough that two `status` requests fit inside it after the gap was
/// seen, however slow the host.
const STALL_MS: u64 = 10_000;
/// The stall starts after this many controller cycles (3 s at 1 kHz).
const STALL_AFTER: u64 = 3000;
/// Generous: start-up and state changes on a shared host.
const TIMEOUT: Duration = Duration::from_secs(40);

/// The datagrams one daemon sent, each with its arrival time.
type Inbox = Arc<Mutex<Vec<(Instant, String)>>>;

/// Binds `path` and collects its datagrams on a thread of its own.
fn listen(path: &Path) -> Inbox {
    let _ = std::fs::remove_file(path);
    let sock = UnixDatagram::bind(path).expect("cannot bind the notify socket");
    sock.set_read_timeout(Some(Duration::from_millis(100)))
        .expect("cannot set a read timeout");
    let inbox: Inbox = Arc::default();
    let sink = Arc::clone(&inbox);
    std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        loop {
            match sock.recv(&mut buf) {
                Ok(n) => {
                    let text = String::from_utf8_lossy(&buf[..n]).to_string();
                    sink.lock().expect("inbox").push((Instant::now(), text));
                }
                Err(e)
                    if e.kind() == std::io::ErrorKind::WouldBlock
                        || e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(_) => return,
            }
        }
    });
    inbox
}

/// The arrival times of the datagrams holding `line` (e.g. `WATCHDOG=1`).
fn times(inbox: &Inbox, line: &str) -> Vec<Instant> {
    inbox
        .lock()
        .expect("inbox")
        .iter()
        .filter(|(_, m)| m.lines().any(|l| l == line))
        .map(|(t, _)| *t)
        .collect()
}

fn wait_for(what: &str, timeout: Duration, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `exe args` with the notification environment, `WATCHDOG_PID` set to the daemon's own pid
/// (the shell execs it, so `$$` is its pid).
fn notified(exe: PathBuf, args: &[&str], socket: &Path, log: &Path) -> Daemon {
    let log = std::fs::File::create(log).expect("cannot create the daemon's log");
    Daemon(
        Command::new("/bin/sh")
            .arg("-c")
            .arg("WATCHDOG_PID=$$; export WATCHDOG_PID; exec \"$0\" \"$@\"")
            .arg(exe)
            .args(args)
            .env("NOTIFY_SOCKET", socket)
            .env("WATCHDOG_USEC", WATCHDOG_USEC.to_string())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("cannot start the daemon"),
    )
}

/// The controller's answer to `status`: (its line, the cycle count in it).
fn status() -> (String, u64) {
    let out = armloop(&["ctl", ARM, "status"]);
    let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
    assert_eq!(
        out.status.code(),
        Some(0),
        "status was not answered: {text} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cycles = text
        .split("cycles ")
        .nth(1)
        .and_then(|s| s.split(',').next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no cycle count in `{text}`"));
    (text, cycles)
}

#[test]
fn ready_then_watchdog_only_while_the_loop_ticks() {
    let _serial = serial();
    let dir = scratch("systemd_notify");
    let text =
        std::fs::read_to_string(armloop_tests::workspace_root().join("scenarios/default.toml"))
            .expect("default scenario");
    let text = tolerant_of_host_stalls(&text, false).replacen(
        "arm_name = \"arm0\"",
        &format!("arm_name = \"{ARM}\""),
        1,
    );
    let scenario = dir.join("scenario.toml");
    std::fs::write(&scenario, text).expect("cannot write the scenario");
    let scenario = scenario.display().to_string();
    let out = dir.join("run");
    std::fs::create_dir_all(&out).expect("run folder");
    let out_s = out.display().to_string();

    let plant_inbox = listen(&dir.join("plant.sock"));
    let ctl_inbox = listen(&dir.join("ctl.sock"));
    let mut plant = notified(
        bin("plant-emulator"),
        &["run", "--scenario", &scenario, "--out", &out_s],
        &dir.join("plant.sock"),
        &dir.join("plant.log"),
    );
    wait_for("the plant's READY=1", TIMEOUT, || {
        !times(&plant_inbox, "READY=1").is_empty()
    });
    let stall_after = STALL_AFTER.to_string();
    let stall_ms = STALL_MS.to_string();
    let mut controller = notified(
        bin("controller"),
        &[
            "--service",
            "--scenario",
            &scenario,
            "--out",
            &out_s,
            "--inject-stall-after",
            &stall_after,
            "--inject-stall-ms",
            &stall_ms,
        ],
        &dir.join("ctl.sock"),
        &dir.join("controller.log"),
    );
    wait_for("the controller's READY=1", TIMEOUT, || {
        !times(&ctl_inbox, "READY=1").is_empty()
    });
    let ready = times(&ctl_inbox, "READY=1")[0];
    // Periodic keep-alives after READY, from both.
    wait_for("5 controller keep-alives", TIMEOUT, || {
        times(&ctl_inbox, "WATCHDOG=1")
            .iter()
            .filter(|t| **t > ready)
            .count()
            >= 5
    });
    assert!(times(&plant_inbox, "WATCHDOG=1").len() >= 5);
    assert!(
        times(&ctl_inbox, "WATCHDOG=1").iter().all(|t| *t > ready),
        "a keep-alive came before READY=1"
    );

    // The stall: no controller keep-alive for GAP.
    let last_before = || *times(&ctl_inbox, "WATCHDOG=1").last().expect("keep-alives");
    wait_for("a gap in the controller's keep-alives", TIMEOUT, || {
        last_before().elapsed() > GAP
    });
    let gap_from = last_before();
    let plant_before = times(&plant_inbox, "WATCHDOG=1").len();
    // The process lives on: its service thread answers, and the loop's cycle count stands.
    let (first, c1) = status();
    std::thread::sleep(Duration::from_millis(300));
    let (second, c2) = status();
    assert_eq!(
        times(&ctl_inbox, "WATCHDOG=1").last(),
        Some(&gap_from),
        "the stall ended before both status answers came: the host was too slow for this test"
    );
    assert_eq!(
        c1, c2,
        "the loop cycled during the gap in keep-alives: {first} / {second}"
    );
    assert!(
        controller.0.try_wait().expect("try_wait").is_none(),
        "the controller died during the stall"
    );
    // The plant's loop was never stalled: its keep-alives went on.
    assert!(
        times(&plant_inbox, "WATCHDOG=1").len() > plant_before,
        "the plant's keep-alives stopped too"
    );

    // The stall ends: the loop ticks again (braked or with a latched fault) and is fed again.
    wait_for(
        "the controller's keep-alives to resume",
        Duration::from_millis(STALL_MS) + TIMEOUT,
        || times(&ctl_inbox, "WATCHDOG=1").last() != Some(&gap_from),
    );
    let resumed = *times(&ctl_inbox, "WATCHDOG=1")
        .iter()
        .find(|t| **t > gap_from)
        .expect("a keep-alive after the gap");
    let gap = resumed - gap_from;
    assert!(
        gap >= Duration::from_millis(STALL_MS / 2),
        "the gap ({gap:?}) is far shorter than the {STALL_MS} ms stall"
    );
    wait_for("3 keep-alives after the stall", TIMEOUT, || {
        times(&ctl_inbox, "WATCHDOG=1")
            .iter()
            .filter(|t| **t >= resumed)
            .count()
            >= 3
    });
    let (after, c3) = status();
    assert!(c3 > c2, "the loop did not cycle after the stall: {after}");
    assert!(
        ctl_inbox
            .lock()
            .expect("inbox")
            .iter()
            .any(|(_, m)| m.contains("STATUS=loop not ticking")),
        "no STATUS line said the loop stalled"
    );

    // SIGTERM: STOPPING=1 from each, the controller first.
    assert_eq!(
        controller.stop(),
        Some(0),
        "the controller did not end cleanly"
    );
    wait_for("the controller's STOPPING=1", TIMEOUT, || {
        !times(&ctl_inbox, "STOPPING=1").is_empty()
    });
    assert_eq!(plant.stop(), Some(0), "the plant did not end cleanly");
    wait_for("the plant's STOPPING=1", TIMEOUT, || {
        !times(&plant_inbox, "STOPPING=1").is_empty()
    });
    // The heartbeat and the stall cost the loop no allocation.
    let report = read_json(&out.join("controller-report.json"));
    assert_eq!(report["rt"]["allocations_in_loop"].as_u64(), Some(0));
}
