//! Issue 10, finding 19 (the overflow): a forged `u64::MAX` sequence number latches a
//! sequence gap and counts what it skipped, without overflowing on the frames after it.

use armloop_rt::EventLog;
use controller::safety::{SensorVerdict, SensorWatchdog};
use ipc_types::SensorFrame;

#[test]
fn f19_forged_max_sequence_does_not_overflow() {
    let mut w = SensorWatchdog::new(10, 3);
    let mut ev = EventLog::with_capacity(8);
    w.observe_sequence(1);
    w.observe_sequence(u64::MAX);
    assert_eq!(w.frames_lost, u64::MAX - 2, "2 ..= MAX-1 never arrived");
    // After the forged number, more frames: nothing is newer, nothing more is lost.
    w.observe_sequence(u64::MAX);
    w.observe_sequence(2);
    assert_eq!(
        w.frames_lost,
        u64::MAX - 2,
        "frames after a forged u64::MAX sequence changed the lost count (overflow)"
    );
    let mut f = SensorFrame::zeroed();
    f.header.sequence = u64::MAX;
    f.header.sample_time_ns = 1;
    assert_eq!(w.check(Some(&f), 2, &mut ev), SensorVerdict::Fault);
    assert_eq!(ev.events()[0].kind, "sequence_gap");
}
