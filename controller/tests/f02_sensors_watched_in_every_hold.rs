//! Issue 10, finding 2: during every hold the sensor watchdog keeps judging, so a plant that
//! dies or goes stale brakes the arm at once, after an operator stop as after a limit or a
//! deadline fault (those two already did: the second test keeps it so).

mod stop_rig;

use ipc_types::command_flags;
use stop_rig::{is_brake, Cause, Rig};

/// After `cause` and a few cycles of hold, the plant dies: the very next cycle brakes.
fn peer_death_brakes(cause: Cause) {
    let mut r = Rig::new();
    r.run_clean(100);
    r.latch(cause);
    for _ in 0..10 {
        let q = r.q0;
        assert_eq!(r.fresh(q).flags, command_flags::ENABLE, "{cause:?}: hold");
    }
    let now = r.now();
    r.c.peer_died(now, &mut r.ev);
    // The last frames the dead plant sent may still be queued: a fresh one arrives.
    let q = r.q0;
    let out = r.fresh(q);
    assert!(
        is_brake(&out),
        "{cause:?}: the plant died during the hold and the cycle still holds: {out:?} \
         (events {:?})",
        r.ev.events()
    );
    assert!(r.logged("sensor_stale"), "{cause:?}: {:?}", r.ev.events());
}

#[test]
fn f02_plant_death_during_any_hold_brakes_at_once() {
    for cause in Cause::ALL {
        peer_death_brakes(cause);
    }
}

#[test]
fn f02_sensor_checks_keep_running_after_limit_and_deadline_faults() {
    for cause in [Cause::LimitExceeded, Cause::DeadlineFault] {
        peer_death_brakes(cause);
        // A plant that goes silent during the hold: braked by the stale rule, well before
        // the 3 s hold ends.
        let mut r = Rig::new();
        r.run_clean(100);
        r.latch(cause);
        let braked = (0..1000).position(|_| is_brake(&r.step(None)));
        assert!(
            braked.is_some_and(|i| i >= 2),
            "{cause:?}: silent plant during the hold: braked on cycle {braked:?}"
        );
        assert!(r.logged("sensor_stale"), "{cause:?}");
    }
}
