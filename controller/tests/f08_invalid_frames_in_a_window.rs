//! Issue 10, finding 8 (controller side): invalid sensor frames interleaved with valid ones
//! latch `invalid_frame` once they are too many in a sliding window, not only in a row; an
//! isolated one does not.

use armloop_rt::EventLog;
use controller::safety::{SensorVerdict, SensorWatchdog};
use ipc_types::SensorFrame;

fn frame(seq: u64, valid: bool) -> SensorFrame {
    let mut f = SensorFrame::zeroed();
    f.header.sequence = seq;
    f.header.sample_time_ns = seq * 1_000_000;
    if !valid {
        f.q[0] = f64::NAN;
    }
    f
}

/// Feeds frames, every `every`-th one invalid, for `n` cycles; returns the cycle that
/// latched, if one did.
fn run(every: u64, n: u64) -> (Option<u64>, EventLog) {
    let mut w = SensorWatchdog::new(1000, 3);
    let mut ev = EventLog::with_capacity(64);
    for seq in 1..=n {
        w.observe_sequence(seq);
        let v = w.check(
            Some(&frame(seq, seq % every != 0)),
            seq * 1_000_000,
            &mut ev,
        );
        if v == SensorVerdict::Fault {
            return (Some(seq), ev);
        }
    }
    (None, ev)
}

#[test]
fn f08_interleaved_invalid_frames_latch_within_a_window() {
    // Every other frame invalid: half the data is garbage, and a valid frame in between
    // reset the in-a-row count every time.
    let (latched, ev) = run(2, 1000);
    assert!(
        latched.is_some_and(|s| s <= 64),
        "every other frame invalid for 1000 frames: latched at {latched:?}"
    );
    assert_eq!(ev.events()[0].kind, "invalid_frame");
}

#[test]
fn f08_isolated_invalid_frames_do_not_latch() {
    let (latched, _) = run(100, 5000);
    assert_eq!(latched, None, "one invalid frame in 100 latched");
}
