//! The velocity estimate divides by the time between the samples, not by one period per
//! sequence number: a plant that skipped releases in a host stall numbers its next frame one
//! on though it was sampled many periods later (found by the soak: a 14-period stall read
//! 12.98 rad/s against a 12.57 rad/s limit and latched `limit_exceeded`).

mod stop_rig;

use arm_model::Vec2;
use stop_rig::Rig;

#[test]
fn a_frame_after_a_plant_stall_is_differenced_over_the_time_it_took() {
    let mut r = Rig::new();
    r.run_clean(50);
    // The plant stalls for 14 periods: nothing new arrives.
    const STALL_PERIODS: u64 = 14;
    for _ in 0..STALL_PERIODS {
        r.step(None);
    }
    // Its next frame, numbered one on, sampled 15 periods after the last: the arm moved at
    // 1 rad/s on joint 1 meanwhile.
    let speed = 1.0; // rad/s
    let elapsed_s = (STALL_PERIODS + 1) as f64 * r.period_ns as f64 * 1e-9;
    let q = r.q0 + Vec2::new(speed * elapsed_s, 0.0);
    let out = r.fresh(q);
    assert!(out.fresh, "{out:?}");
    let (_, dq) = r.c.pose().expect("a frame was used");
    // The default estimator low-passes the backward difference: the estimate moves from 0
    // towards the true 1 rad/s and cannot pass it; over one period per number it would read
    // alpha(1 ms) x 15 rad/s, about 2.6 rad/s.
    assert!(
        dq[0] > 0.0 && dq[0] <= speed + 1e-9,
        "after a {STALL_PERIODS}-period stall the estimate is {} rad/s for a joint moving at {speed} rad/s",
        dq[0]
    );
}
