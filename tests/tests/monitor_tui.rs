//! Issue 13's live monitor in a real terminal: `armloop monitor arm0` runs in a pseudo-terminal
//! (40 × 140, TERM=xterm-256color) against a service-mode arm; the test reads the screen
//! through a terminal emulator, checks the state and the law against the arm's own status
//! frame and the shown q1 and q2 against a telemetry frame it reads itself, presses `s` and sees the
//! **plant** brake (the drive-state bits of its sensor frames), then `q`: the monitor exits 0
//! with the terminal restored (alternate screen left, raw mode off). A second test ends it
//! with SIGTERM instead: the same exit and the same restored terminal.

mod monitor_common;

use armloop_tests::serial;
use ipc_types::sensor_status;
use monitor_common::{ctl, numbers_after, up, word_after, Observer, PtyMonitor, ARM, TIMEOUT};
use std::time::Instant;

/// The hold law keeps a resting arm within a few encoder counts; the screen shows the newest
/// frame of up to 100 ms ago with 4 decimals. 0.005 rad is far below any mix-up (q2, degrees,
/// the reference of the ellipse) and far above the hold's noise.
const Q_TOLERANCE_RAD: f64 = 0.005;

#[test]
fn monitor_in_a_pty_shows_the_arm_and_its_stop_key_brakes_the_plant() {
    let _serial = serial();
    let _up = up("monitor_tui");
    let mut obs = Observer::open();
    ctl(&["start", "default"]);
    obs.wait_state("running");

    let mut mon = PtyMonitor::spawn(&[ARM]);
    mon.wait_for("state running", |rows| {
        (word_after(rows, "state ")? == "running").then_some(())
    });
    let status = obs.status_now();
    let law = status.law.or_empty().to_string();
    let shown_law = mon.wait_for("the law", |rows| word_after(rows, "law "));
    assert_eq!(
        shown_law, law,
        "the monitor shows another law than the status frame"
    );

    // At rest under the hold law, q1 on the screen must be the telemetry's q1.
    ctl(&["hold"]);
    obs.wait_state("holding");
    mon.wait_for("state holding", |rows| {
        (word_after(rows, "state ")? == "holding").then_some(())
    });
    let start = Instant::now();
    let (shown, telemetry) = loop {
        let t = obs.telemetry_now().q;
        let shown = numbers_after(&mon.rows(), "q     [rad]");
        if shown.len() >= 2
            && (shown[0] - t[0]).abs() <= Q_TOLERANCE_RAD
            && (shown[1] - t[1]).abs() <= Q_TOLERANCE_RAD
        {
            break (shown, t);
        }
        assert!(
            start.elapsed() < TIMEOUT,
            "the shown q {shown:?} never matched the telemetry's {t:.4?} rad within \
             {Q_TOLERANCE_RAD} rad; screen:\n{}",
            mon.rows().join("\n")
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    // Not a comparison of zeros: the default ellipse needs the elbow bent (q2 ≈ 0.5 rad).
    assert!(telemetry[1].abs() > 0.1, "q2 {:.4} rad", telemetry[1]);
    eprintln!(
        "q shown {shown:?} rad, telemetry {telemetry:.4?} rad; screen:\n{}",
        mon.rows().join("\n")
    );

    // The plant runs before the stop key...
    let f = obs.sensor_now();
    assert_eq!(
        f.status & sensor_status::BRAKED,
        0,
        "the plant is braked before the stop key: {:#x}",
        f.status
    );
    mon.press("s");
    // ...and brakes on the stop request after it: the plant's own truth.
    let start = Instant::now();
    loop {
        let f = obs.sensor_now();
        if f.has(sensor_status::BRAKED | sensor_status::STOP_REQUESTED) {
            break;
        }
        assert!(
            start.elapsed() < TIMEOUT,
            "the plant never braked after `s`: status bits {:#x}; screen:\n{}",
            f.status,
            mon.rows().join("\n")
        );
    }
    mon.wait_for("the stop's answer", |rows| {
        rows.iter().any(|r| r.contains("stop: done")).then_some(())
    });
    mon.wait_for("state faulted", |rows| {
        (word_after(rows, "state ")? == "faulted").then_some(())
    });

    assert!(
        mon.on_alternate_screen(),
        "the monitor drew on the main screen"
    );
    mon.press("q");
    assert_eq!(mon.wait_exit(), 0, "the monitor did not exit 0 on q");
    mon.assert_restored("after q");
}

/// `kill PID` (SIGTERM, what a service manager or a closing session sends) ends the monitor as
/// `q` does: exit 0 and the terminal restored. With the signal's default action it died raw
/// and on the alternate screen, leaving the user's shell unusable.
#[test]
fn sigterm_ends_the_monitor_with_the_terminal_restored() {
    let _serial = serial();
    let _up = up("monitor_tui_sigterm");
    // The arm as `up` leaves it: parked, braked (README "The safe start").
    let mut mon = PtyMonitor::spawn(&[ARM]);
    mon.wait_for("state braked", |rows| {
        (word_after(rows, "state ")? == "braked").then_some(())
    });
    assert!(
        mon.on_alternate_screen(),
        "the monitor drew on the main screen"
    );
    // SAFETY: kill with the pid of our own child, which has not been waited for yet.
    let rc = unsafe { libc::kill(mon.child.id() as libc::pid_t, libc::SIGTERM) };
    assert_eq!(rc, 0, "kill: {}", std::io::Error::last_os_error());
    assert_eq!(mon.wait_exit(), 0, "the monitor did not exit 0 on SIGTERM");
    mon.assert_restored("after SIGTERM");
}
