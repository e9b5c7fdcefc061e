//! Issue 10, finding 1: the hold before the brake stays closed-loop on validated fresh frames,
//! and brakes at once when the sensors turn untrustworthy during it, by the same rules as
//! while running (stale limit, invalid frames, sequence gap, a plant-side brake), never on
//! the first frame that is merely not new. Every case runs after each of the faults that
//! hold first (an operator stop, a limit, a deadline budget).

mod stop_rig;

use arm_model::Vec2;
use ipc_types::command_flags;
use stop_rig::{hold_torque, is_brake, plant_braked, Cause, Rig};

#[test]
fn f01_hold_uses_fresh_frames() {
    for cause in Cause::ALL {
        let mut r = Rig::new();
        r.run_clean(100);
        let q_hold = r.latch(cause);
        for i in 1..=50 {
            // The arm sags away from the hold pose: the hold must see it and push back.
            let q = q_hold + Vec2::new(1e-3 * i as f64, -5e-4 * i as f64);
            let out = r.fresh(q);
            assert_eq!(
                out.flags,
                command_flags::ENABLE,
                "{cause:?}, hold cycle {i}: {out:?}"
            );
            assert!(
                out.fresh && out.sensor_sequence == r.seq,
                "{cause:?}, hold cycle {i}: the hold used frame {} (fresh: {}), not the newest {}",
                out.sensor_sequence,
                out.fresh,
                r.seq
            );
            let want = hold_torque(q_hold, q);
            assert!(
                (out.tau - want).norm() < 1e-12,
                "{cause:?}, hold cycle {i}: hold torque {:?} is not the hold law on the fresh \
                 q = {:?} (expected {:?}): the hold runs blind",
                out.tau,
                q,
                want
            );
        }
    }
}

/// After `cause`, feeds `bad` (a cycle's frame, given the rig) until the cycle brakes; the
/// brake must come in the very cycle that logs `kind`, after at least `tolerated` cycles
/// that still hold, within `within` cycles, and stay.
fn brakes_on(
    cause: Cause,
    kind: &str,
    tolerated: u64,
    within: u64,
    mut bad: impl FnMut(&mut Rig) -> Option<ipc_types::SensorFrame>,
) {
    let mut r = Rig::new();
    r.run_clean(100);
    r.latch(cause);
    let mut braked_at = None;
    for i in 0..within {
        let f = bad(&mut r);
        let out = r.step(f);
        if out.flags & command_flags::BRAKE != 0 {
            assert!(
                is_brake(&out),
                "{cause:?}/{kind}: a brake with torque: {out:?}"
            );
            braked_at = Some(i);
            r.k -= 1; // event_now looks at the cycle just run
            assert!(
                r.event_now(kind),
                "{cause:?}/{kind}: braked on cycle {i} without `{kind}` in that cycle: {:?}",
                r.ev.events()
            );
            r.k += 1;
            break;
        }
        assert_eq!(
            out.flags,
            command_flags::ENABLE,
            "{cause:?}/{kind}: cycle {i}: {out:?}"
        );
    }
    let Some(at) = braked_at else {
        panic!(
            "{cause:?}/{kind}: still holding after {within} cycles of untrustworthy sensors \
             (no `{kind}`: {:?})",
            r.ev.events()
        );
    };
    assert!(
        at >= tolerated,
        "{cause:?}/{kind}: braked on cycle {at}, before {tolerated} cycles"
    );
    for i in 0..20 {
        let q = r.q0;
        let out = r.fresh(q);
        assert!(
            is_brake(&out),
            "{cause:?}/{kind}: released {i} cycles after: {out:?}"
        );
    }
}

#[test]
fn f01_hold_brakes_on_stale_sensors_but_not_on_one_missing_frame() {
    for cause in Cause::ALL {
        // The stale limit is the scenario's (100 ms at 1 kHz by default); the hold is 3 s.
        brakes_on(cause, "sensor_stale", 2, 1000, |_| None);
    }
}

#[test]
fn f01_hold_brakes_on_invalid_frames_but_not_on_the_first() {
    for cause in Cause::ALL {
        brakes_on(cause, "invalid_frame", 1, 100, |r| {
            let mut f = r.next_frame(r.q0);
            f.q[0] = f64::NAN;
            Some(f)
        });
    }
}

#[test]
fn f01_hold_brakes_on_a_sequence_gap() {
    for cause in Cause::ALL {
        brakes_on(cause, "sequence_gap", 0, 1, |r| {
            r.seq += 4;
            Some(r.next_frame(r.q0))
        });
    }
}

#[test]
fn f01_hold_brakes_on_a_plant_side_brake() {
    for cause in Cause::ALL {
        brakes_on(cause, "plant_braked", 0, 1, |r| {
            Some(plant_braked(r.next_frame(r.q0)))
        });
    }
}

#[test]
fn f01_hold_brakes_on_old_samples_by_the_stale_rule() {
    // Added with the fix of finding 4 (sample age), so not part of the failing-before set.
    for cause in Cause::ALL {
        brakes_on(cause, "sensor_stale", 2, 1000, |r| {
            let mut f = r.next_frame(r.q0);
            f.header.sample_time_ns -= 50 * r.period_ns;
            Some(f)
        });
    }
}
