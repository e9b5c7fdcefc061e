//! Issue 10, finding 17: properties of the whole `ControllerCycle` on any stream of frames
//! (new, repeated, missing, invalid, jumping ahead, sampled long ago) with faults latched at
//! any time (an operator stop, deadline misses, the plant's death): the reference and the law
//! never advance without a fresh frame, and after a fault every output is the hold law's
//! output on the newest valid frame, clamped to the torque limits, or the brake, and nothing
//! else; a fault of the sensors brakes at once, and a brake stays.

mod stop_rig;

use arm_model::Vec2;
use ipc_types::{command_flags, SensorFrame};
use proptest::prelude::*;
use std::sync::atomic::Ordering;
use stop_rig::{hold_torque, is_brake, Rig};

/// The torque limit of these runs (N m): below the hold's bias, so the clamp shows.
const TAU_MAX: f64 = 0.2;

/// One cycle's input.
#[derive(Debug, Clone, Copy)]
enum Input {
    /// A new valid frame at the start pose plus `dq` (rad).
    Fresh(f64),
    /// Nothing arrived.
    Nothing,
    /// The last frame again.
    Repeat,
    /// A new frame whose q is NaN.
    Invalid,
    /// A new valid frame, 4 numbers ahead (frames lost).
    Jump,
    /// A new valid frame sampled 1 s ago.
    Old,
}

/// What happens before a cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Event {
    None,
    OperatorStop,
    DeadlineMiss,
    PeerDied,
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        30 => (-0.05f64..0.05).prop_map(Input::Fresh),
        4 => Just(Input::Nothing),
        3 => Just(Input::Repeat),
        1 => Just(Input::Invalid),
        1 => Just(Input::Jump),
        1 => Just(Input::Old),
    ]
}

fn event() -> impl Strategy<Value = Event> {
    prop_oneof![
        120 => Just(Event::None),
        1 => Just(Event::OperatorStop),
        6 => Just(Event::DeadlineMiss),
        1 => Just(Event::PeerDied),
    ]
}

fn rig() -> Rig {
    let mut r = Rig::with_tau_max([TAU_MAX, TAU_MAX]);
    r.run_clean(20);
    r
}

/// The frame of `input`, or `None`; and whether it is a valid frame newer than any before
/// (the only kind the cycle may use), by the test's own account.
fn frame_of(
    r: &mut Rig,
    input: Input,
    last: &mut Option<SensorFrame>,
) -> (Option<SensorFrame>, bool) {
    let q0 = r.q0;
    let f = match input {
        Input::Fresh(d) => Some(r.next_frame(q0 + Vec2::new(d, -d))),
        Input::Nothing => None,
        Input::Repeat => *last,
        Input::Invalid => {
            let mut f = r.next_frame(q0);
            f.q[0] = f64::NAN;
            Some(f)
        }
        Input::Jump => {
            r.seq += 4;
            Some(r.next_frame(q0))
        }
        Input::Old => {
            let mut f = r.next_frame(q0);
            f.header.sample_time_ns -= 1_000_000_000;
            Some(f)
        }
    };
    let usable = matches!(input, Input::Fresh(_));
    if f.is_some() {
        *last = f;
    }
    (f, usable)
}

fn clamp(t: Vec2) -> Vec2 {
    Vec2::new(t[0].clamp(-TAU_MAX, TAU_MAX), t[1].clamp(-TAU_MAX, TAU_MAX))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]

    #[test]
    fn f17_no_reference_advance_or_law_step_without_fresh_frames(
        steps in prop::collection::vec(input(), 1..300)
    ) {
        let mut r = rig();
        let mut last = None;
        for (k, input) in steps.iter().enumerate() {
            let (f, _) = frame_of(&mut r, *input, &mut last);
            let t_ref = r.c.reference_time_s();
            let law_steps = r.calls.steps.load(Ordering::Relaxed);
            let out = r.step(f);
            if !out.fresh {
                prop_assert_eq!(r.c.reference_time_s(), t_ref, "cycle {} ({:?}): the reference advanced", k, input);
                prop_assert_eq!(r.calls.steps.load(Ordering::Relaxed), law_steps, "cycle {} ({:?}): the law stepped", k, input);
            }
        }
    }

    #[test]
    fn f17_after_a_fault_only_the_clamped_hold_or_the_brake(
        steps in prop::collection::vec((event(), input()), 1..300)
    ) {
        let mut r = rig();
        let mut last = None;
        let mut newest_valid_q = r.q0;
        let mut q_hold: Option<Vec2> = None;
        let mut braked = false;
        for (k, (event, input)) in steps.iter().enumerate() {
            let now = r.now();
            match event {
                Event::None => {}
                Event::OperatorStop => r.c.operator_stop(now, &mut r.ev),
                Event::DeadlineMiss => r.c.on_deadline(0, true, now, &mut r.ev),
                Event::PeerDied => r.c.peer_died(now, &mut r.ev),
            }
            let (f, usable) = frame_of(&mut r, *input, &mut last);
            let faulted_before = r.c.latched().is_some();
            let out = r.step(f);
            if usable && !braked {
                newest_valid_q = Vec2::new(f.unwrap().q[0], f.unwrap().q[1]);
            }
            if r.c.latched().is_none() {
                continue;
            }
            // The pose held: the newest valid frame's when the fault was first seen.
            let hold = *q_hold.get_or_insert(newest_valid_q);
            let sensor_fault = r.ev.events().iter().any(|e| {
                ["sensor_stale", "invalid_frame", "sequence_gap", "plant_braked"].iter().any(|k| e.kind == *k)
            });
            if braked || sensor_fault {
                prop_assert!(is_brake(&out), "cycle {} ({:?}, {:?}): not braked (sensor fault {}, braked before {}): {:?}", k, event, input, sensor_fault, braked, out);
            }
            if is_brake(&out) {
                braked = true;
                continue;
            }
            prop_assert_eq!(out.flags, command_flags::ENABLE, "cycle {}: neither the hold nor the brake", k);
            let want = clamp(hold_torque(hold, newest_valid_q));
            prop_assert!(
                (out.tau - want).norm() < 1e-12,
                "cycle {} ({:?}, {:?}, faulted before: {}): {:?} is not the clamped hold {:?} on the newest valid q {:?}",
                k, event, input, faulted_before, out.tau, want, newest_valid_q
            );
        }
    }
}
