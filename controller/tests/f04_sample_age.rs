//! Issue 10, finding 4 (controller side): a frame with a new sequence number is fresh only if
//! its sample is: not older than the cycle's bound on sample age (a few periods, see
//! `controller::safety::MAX_SAMPLE_AGE_PERIODS`), and sampled after the last frame used. A
//! stuck or stalled sensor path that keeps numbering old samples is counted and, persisting,
//! latches `sensor_stale` by the stale rule.

mod stop_rig;

use ipc_types::command_flags;
use stop_rig::{is_brake, Rig};

#[test]
fn f04_an_old_sample_is_not_fresh_and_persisting_latches_sensor_stale() {
    let mut r = Rig::new();
    r.run_clean(50);
    let used = r.seq;
    let mut braked = None;
    for i in 0..1000 {
        let q = r.q0;
        let mut f = r.next_frame(q);
        // Numbered anew, but sampled 50 ms ago.
        f.header.sample_time_ns -= 50 * r.period_ns;
        let out = r.step(Some(f));
        if is_brake(&out) {
            braked = Some(i);
            break;
        }
        assert!(
            !out.fresh && out.sensor_sequence == used,
            "cycle {i}: a sample 50 periods old was taken as fresh: {out:?}"
        );
        assert_eq!(out.flags, command_flags::ENABLE, "cycle {i}");
    }
    assert!(
        braked.is_some_and(|i| i >= 2) && r.logged("sensor_stale"),
        "old samples only: braked on cycle {braked:?}, events {:?}",
        r.ev.events()
    );
}

#[test]
fn f04_a_sample_time_that_does_not_advance_is_not_fresh() {
    let mut r = Rig::new();
    r.run_clean(50);
    let used = r.seq;
    let stamp = r.sample_ns() - r.period_ns;
    let q = r.q0;
    let mut f = r.next_frame(q);
    f.header.sample_time_ns = stamp; // the last frame's stamp, under a new number
    let out = r.step(Some(f));
    assert!(
        !out.fresh && out.sensor_sequence == used,
        "a new number on the last frame's sample was taken as fresh: {out:?}"
    );
    // The next genuinely new sample is used.
    let out = r.fresh(q);
    assert!(out.fresh && out.sensor_sequence == r.seq, "{out:?}");
}
