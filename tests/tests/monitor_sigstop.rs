//! A monitor that hangs changes nothing in the loop: `armloop monitor arm0` runs in a
//! pseudo-terminal against a running service-mode arm and is stopped with SIGSTOP for 5 s,
//! long enough to fill its telemetry queue (256 frames, 0.256 s at 1 kHz) many times over.
//! Meanwhile the arm keeps running without a fault: its status frames' cycles advance at the
//! loop's rate, no fault latches, the plant is not braked. After SIGCONT the monitor shows the
//! frames it missed and quits on `q` with exit 0.

mod monitor_common;

use armloop_tests::{kill, serial};
use ipc_types::sensor_status;
use monitor_common::{ctl, numbers_after, up, word_after, Observer, PtyMonitor, ARM};
use std::time::{Duration, Instant};

const STOPPED: Duration = Duration::from_secs(5);

#[test]
fn a_sigstopped_monitor_changes_nothing_in_the_loop() {
    let _serial = serial();
    let _up = up("monitor_sigstop");
    let mut obs = Observer::open();
    ctl(&["hold"]);
    obs.wait_state("holding");

    let mut mon = PtyMonitor::spawn(&[ARM]);
    mon.wait_for("state holding", |rows| {
        (word_after(rows, "state ")? == "holding").then_some(())
    });
    let missed_before = mon.wait_for("the telemetry count", |rows| {
        numbers_after(rows, "missed ").first().copied()
    });

    kill(mon.child.id(), libc::SIGSTOP);
    let first = obs.status_now();
    let start = Instant::now();
    let mut samples = 0;
    while start.elapsed() < STOPPED {
        // The test's own telemetry subscriber keeps up (200 frames per status frame, 256
        // queued), so only the stopped monitor's queue overflows.
        while let Ok(Some(_)) = obs.telemetry.receive() {}
        let s = obs.status_now();
        samples += 1;
        let state = ipc_types::ServiceState::from_raw(s.state).map(|s| s.as_str());
        assert_eq!(
            state,
            Some("holding"),
            "the state changed while the monitor was stopped (fault `{}`)",
            s.fault.or_empty()
        );
        assert_eq!(s.fault.or_empty(), "", "a fault latched");
        let plant = obs.sensor_now();
        assert_eq!(
            plant.status & sensor_status::BRAKED,
            0,
            "the plant braked while the monitor was stopped: {:#x}",
            plant.status
        );
    }
    let last = obs.status_now();
    let elapsed_ns = last.header.sample_time_ns - first.header.sample_time_ns;
    let cycles = last.cycles - first.cycles;
    eprintln!(
        "{cycles} cycles in {:.2} s while the monitor was stopped ({samples} status frames)",
        elapsed_ns as f64 * 1e-9
    );
    // At 1 kHz: one cycle per ms of the status frames' own clock, less what the host's stalls
    // skip (counted as misses); a blocked loop would add none.
    assert!(
        cycles as f64 >= 0.5 * elapsed_ns as f64 / 1e6,
        "the loop ran {cycles} cycles in {} ms while the monitor was stopped",
        elapsed_ns / 1_000_000
    );
    kill(mon.child.id(), libc::SIGCONT);
    // The monitor counts the frames the channel overwrote while it slept.
    let missed_after = mon.wait_for("the missed frames", |rows| {
        let m = numbers_after(rows, "missed ").first().copied()?;
        (m > missed_before + 1000.0).then_some(m)
    });
    eprintln!("the monitor counts {missed_after} telemetry frames missed");
    mon.press("q");
    assert_eq!(mon.wait_exit(), 0);
}
