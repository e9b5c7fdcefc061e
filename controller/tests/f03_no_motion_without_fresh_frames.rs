//! Issue 10, finding 3: a cycle without a fresh frame (nothing arrived, or the same frame
//! again) neither advances the reference nor steps the law (no integrator winds up on frozen
//! data); its output is defined: the last command, repeated, marked not fresh.

mod stop_rig;

use arm_model::Vec2;
use std::sync::atomic::Ordering;
use stop_rig::Rig;

#[test]
fn f03_no_reference_advance_or_law_step_without_a_fresh_frame() {
    let mut r = Rig::new();
    r.run_clean(50);
    let q = r.q0 + Vec2::new(0.01, -0.02);
    let steps = r.calls.steps.load(Ordering::Relaxed);
    let repeat = r.next_frame(q);
    assert!(r.step(Some(repeat)).fresh);
    let steps_after_new = r.calls.steps.load(Ordering::Relaxed);
    assert_eq!(steps_after_new, steps + 1);
    for (i, frame) in [None, Some(repeat), None, Some(repeat), None]
        .into_iter()
        .enumerate()
    {
        let before = r.c.reference_time_s();
        let out = r.step(frame);
        assert_eq!(
            r.c.reference_time_s(),
            before,
            "cycle {i} without a fresh frame ({}) advanced the reference",
            if frame.is_some() {
                "the same frame again"
            } else {
                "nothing new"
            }
        );
        assert_eq!(
            r.calls.steps.load(Ordering::Relaxed),
            steps_after_new,
            "cycle {i} without a fresh frame stepped the law"
        );
        assert!(!out.fresh, "cycle {i}: {out:?}");
        assert_eq!(out.sensor_sequence, repeat.header.sequence, "cycle {i}");
        assert_eq!(
            (out.tau, out.flags, out.q),
            (
                (r.q0 - q) * stop_rig::K,
                ipc_types::command_flags::ENABLE,
                q
            ),
            "cycle {i}: not the last command repeated"
        );
    }
    // A fresh frame again: the reference and the law go on.
    let before = r.c.reference_time_s();
    let out = r.fresh(q);
    assert!(out.fresh && r.c.reference_time_s() > before);
    assert_eq!(r.calls.steps.load(Ordering::Relaxed), steps_after_new + 1);
}
