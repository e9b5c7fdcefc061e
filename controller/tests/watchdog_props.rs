//! Property tests of the watchdog's decision logic: for any sequence of inputs (frames new,
//! repeated, missing, invalid or jumping ahead in sequence; late cycles and skipped releases;
//! the handle), no cycle is allowed to move the arm (`Permission::Run`) while a stop condition
//! holds, a latched fault never clears, and a fault of the sensors brakes (no hold). Each
//! stop condition has its own oracle computed from the inputs alone: the stale limit, invalid
//! frames in a row, a sequence gap, the deadline budget (in a row and in the window), a
//! plant-side brake, the limits and the handle. (Issue 10, finding 17.)

use arm_model::Vec2;
use armloop_rt::EventLog;
use controller::deadline::DeadlinePolicy;
use controller::limits::Limits;
use controller::watchdog::{HandleLimits, LawCheck, Permission, Watchdog, WatchdogConfig};
use ipc_types::{sensor_status, SensorFrame};
use proptest::prelude::*;
use std::collections::VecDeque;

const STALE: u32 = 4;
const INVALID: u32 = 2;
const DEADLINE_IN_A_ROW: u32 = 3;
const DEADLINE_IN_WINDOW: usize = 6;
const DEADLINE_WINDOW: usize = 50;

fn config() -> WatchdogConfig {
    WatchdogConfig {
        sensor_stale_cycles: STALE,
        invalid_frame_limit: INVALID,
        deadline: DeadlinePolicy {
            max_consecutive: DEADLINE_IN_A_ROW,
            max_in_window: DEADLINE_IN_WINDOW as u32,
            window_cycles: DEADLINE_WINDOW as u32,
        },
        limits: Limits {
            q_min: Some([-2.0, -2.0]),
            q_max: Some([2.0, 2.0]),
            dq_max: Some([5.0, 5.0]),
            tau_max: Some([1.0, 1.0]),
            motor_torque_max: None,
            tracking_error_max_m: Some(0.05),
        },
        handle: Some(HandleLimits {
            f_u_min: 5.0,
            f_u_alarm: 50.0,
        }),
    }
}

/// One cycle's worth of inputs.
#[derive(Debug, Clone)]
struct Step {
    /// 0: no frame; 1: next sequence; 2: repeat the last sequence; 3: jump ahead.
    frame_kind: u8,
    nan: bool,
    plant_braked: bool,
    deadman_closed: bool,
    force: f64,
    skipped: u64,
    late: bool,
    q: f64,
    tau: f64,
}

fn step() -> impl Strategy<Value = Step> {
    (
        prop_oneof![1 => Just(0u8), 6 => Just(1u8), 1 => Just(2u8), 1 => Just(3u8)],
        prop::bool::weighted(0.03),
        prop::bool::weighted(0.02),
        prop::bool::weighted(0.9),
        0.0f64..70.0,
        prop_oneof![20 => Just(0u64), 1 => 1u64..8],
        prop::bool::weighted(0.05),
        -2.2f64..2.2,
        -1.1f64..1.1,
    )
        .prop_map(
            |(frame_kind, nan, plant_braked, deadman_closed, force, skipped, late, q, tau)| Step {
                frame_kind,
                nan,
                plant_braked,
                deadman_closed,
                force,
                skipped,
                late,
                q,
                tau,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, .. ProptestConfig::default() })]

    #[test]
    fn never_run_while_a_stop_condition_holds(steps in prop::collection::vec(step(), 1..300)) {
        let mut w = Watchdog::new(&config());
        let mut events = EventLog::with_capacity(1024);
        let mut seq = 0u64;
        let mut last_used: Option<SensorFrame> = None;
        let mut without_new = 0u32;
        // The oracles' own state, from the inputs alone.
        let mut invalid_in_a_row = 0u32;
        let mut accepted = 0u64;
        let mut last_sent = 0u64;
        let mut plant_brake_seen = false;
        let mut gap_seen = false;
        let mut misses_in_a_row = 0u32;
        let mut window: VecDeque<bool> = VecDeque::new();
        let mut deadline_latched = false;
        let mut faulted_once = false;
        let mut sensor_faulted_once = false;
        for (k, s) in steps.iter().enumerate() {
            let now = k as u64 * 1_000_000;
            w.on_deadline(s.skipped, s.late, now, &mut events);
            // The budget is in releases of the period (controller/src/deadline.rs): the
            // releases skipped before this cycle are missed, then the cycle's own release is
            // missed when it was late; an on-time cycle after skipped releases ends the run.
            // (The oracle once counted a cycle with skipped releases as one miss without its
            // on-time release: it called late / 1 skipped then on time / late "3 in a row";
            // in releases that is a run of 2 (late, skipped), an on-time release, then 1.)
            let releases = std::iter::repeat_n(true, s.skipped as usize).chain([s.late]);
            for missed in releases {
                misses_in_a_row = if missed { misses_in_a_row + 1 } else { 0 };
                window.push_back(missed);
                if window.len() > DEADLINE_WINDOW { window.pop_front(); }
                if misses_in_a_row >= DEADLINE_IN_A_ROW
                    || window.iter().filter(|m| **m).count() > DEADLINE_IN_WINDOW
                {
                    deadline_latched = true;
                }
            }
            let frame = match s.frame_kind {
                0 => None,
                kind => {
                    seq += match kind { 1 => 1, 2 => 0, _ => 5 };
                    let mut f = SensorFrame::zeroed();
                    f.header.sequence = seq.max(1);
                    // Sampled this cycle (a repeated frame repeats its stamp).
                    f.header.sample_time_ns = f.header.sequence * 1_000_000;
                    f.q = [s.q, -s.q];
                    f.handle_force = [s.force, 0.0];
                    if s.deadman_closed { f.status |= sensor_status::DEADMAN_CLOSED; }
                    if s.plant_braked { f.status |= sensor_status::BRAKED | sensor_status::COMMAND_STALE; }
                    if s.nan { f.q[0] = f64::NAN; }
                    // As the daemon's loop does for every frame received.
                    w.sensor_mut().observe_sequence(f.header.sequence);
                    if last_sent > 0 && f.header.sequence > last_sent + 1 { gap_seen = true; }
                    last_sent = f.header.sequence;
                    // A valid frame newer than the last accepted one is accepted.
                    if s.nan {
                        invalid_in_a_row += 1;
                    } else if f.header.sequence > accepted {
                        invalid_in_a_row = 0;
                        accepted = f.header.sequence;
                        plant_brake_seen |= s.plant_braked;
                    }
                    Some(f)
                }
            };
            let (verdict, before) = w.before_law(frame.as_ref(), last_used.as_ref(), now, &mut events);
            if verdict == controller::safety::SensorVerdict::Fresh {
                last_used = frame;
                without_new = 0;
            } else {
                without_new += 1;
            }
            let tau = Vec2::new(s.tau, 0.0);
            let check = LawCheck { q: Vec2::new(s.q, -s.q), dq: Vec2::zeros(), demand: controller::laws::Demand::JointTorque(tau), x_ref: Vec2::zeros(), tracking_error_m: 0.0 };
            let perm = w.after_law(before, &check, now, &mut events);
            let moving = matches!(perm, Permission::Run | Permission::Hold);

            // Latching: a fault never clears, and from it on the arm never runs or holds on
            // the law again (it stops: the controlled stop or the brake).
            if faulted_once { prop_assert!(w.fault().is_some(), "a latched fault cleared"); }
            if w.fault().is_some() { faulted_once = true; }
            if faulted_once { prop_assert!(!moving, "cycle {}: {:?} after a latched fault", k, perm); }
            // A fault of the sensors brakes at once, and for good.
            if w.sensor().fault().is_some() { sensor_faulted_once = true; }
            if sensor_faulted_once { prop_assert_eq!(perm, Permission::Brake); }
            // Stale: this many cycles without a new frame is a stop condition.
            if without_new >= STALE { prop_assert_eq!(perm, Permission::Brake); }
            // Invalid frames in a row.
            if invalid_in_a_row >= INVALID { prop_assert_eq!(perm, Permission::Brake, "{} invalid frames in a row", invalid_in_a_row); }
            // A jump in the sequence numbers (frames lost on the way).
            if gap_seen { prop_assert_eq!(perm, Permission::Brake, "a sequence gap did not brake"); }
            // The deadline budget: in a row or in the window.
            if deadline_latched { prop_assert!(!moving, "cycle {}: {:?} past the deadline budget", k, perm); }
            // A plant-side latched brake reported in an accepted frame.
            if plant_brake_seen { prop_assert_eq!(perm, Permission::Brake, "the plant's brake did not brake"); }
            // Limits: |tau| above 1 N m or q outside [-2, 2] while moving is a stop condition.
            if moving && last_used.is_some() {
                prop_assert!(s.tau.abs() <= 1.0 && s.q.abs() <= 2.0, "ran past a limit: {:?}", s);
            }
            // The handle: no motion without the user, or past the alarm force.
            if perm == Permission::Run {
                let f = last_used.expect("Run needs a frame");
                prop_assert!(f.has(sensor_status::DEADMAN_CLOSED), "ran with the dead-man switch open");
                let force = f.handle_force[0].abs();
                prop_assert!((5.0..=50.0).contains(&force), "ran with |F_u| = {}", force);
                prop_assert!(f.q.iter().all(|v| v.is_finite()), "ran on an invalid frame");
            }
        }
    }
}
