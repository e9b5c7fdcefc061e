//! The dead-man's handle through a whole controller cycle: switch open, |F_u| below F_u,min or
//! above the alarm force holds the reference within the same cycle, with the event; closing
//! the hand again lets the reference go on from where it stopped.

use armloop_rt::EventLog;
use controller::ControllerCycle;
use ipc_types::{command_flags, sensor_status, SensorFrame};
use scenarios::{HandleConfig, Scenario};

fn cycle() -> (ControllerCycle, Scenario) {
    let mut s = Scenario::builtin("default").unwrap();
    // The test's plant does not follow the reference: no tracking-error limit here.
    s.safety.limits = Default::default();
    s.safety.handle = Some(HandleConfig {
        f_u_min: 5.0,
        f_u_alarm: 50.0,
    });
    (ControllerCycle::from_scenario(&s).unwrap(), s)
}

fn frame(seq: u64, s: &Scenario, closed: bool, force: f64) -> SensorFrame {
    let mut f = SensorFrame::zeroed();
    f.header.sequence = seq;
    f.header.sample_time_ns = seq * 1_000_000;
    f.q = s.plant.initial_q;
    f.handle_force = [0.0, force];
    if closed {
        f.status |= sensor_status::DEADMAN_CLOSED;
    }
    f
}

#[test]
fn releasing_the_handle_freezes_the_reference_in_the_same_cycle() {
    let (mut c, s) = cycle();
    let mut ev = EventLog::with_capacity(64);
    // 1.5 s with a hand on the handle: the reference runs (past the 1 s hold).
    let mut seq = 0;
    for k in 0..1500u64 {
        seq += 1;
        let out = c.step(
            k as f64 * 1e-3,
            k * 1_000_000,
            Some(&frame(seq, &s, true, 10.0)),
            &mut ev,
        );
        assert_eq!(out.flags & command_flags::ENABLE, command_flags::ENABLE);
    }
    let t_before = c.reference_time_s();
    assert!((t_before - 1.499).abs() < 1e-9, "{t_before}");
    for (label, closed, force, kind) in [
        ("released", false, 10.0, "deadman_released"),
        ("too weak", true, 2.0, "force_below_min"),
        ("over the alarm", true, 80.0, "force_over_max"),
    ] {
        let t0 = c.reference_time_s();
        let n_events = ev.events().len();
        for k in 0..200u64 {
            seq += 1;
            let t = (1500 + seq) as f64 * 1e-3;
            let out = c.step(
                t,
                seq * 1_000_000,
                Some(&frame(seq, &s, closed, force)),
                &mut ev,
            );
            assert_eq!(
                c.reference_time_s(),
                t0,
                "{label}: the reference moved on cycle {k}"
            );
            assert_eq!(
                out.flags & command_flags::BRAKE,
                0,
                "{label}: a hold is not a brake"
            );
        }
        assert_eq!(ev.events()[n_events].kind, kind, "{label}");
        assert_eq!(
            ev.events().len(),
            n_events + 1,
            "{label}: one event per transition"
        );
        // Hand back on: the reference goes on from where it stopped.
        seq += 1;
        c.step(
            (1500 + seq) as f64 * 1e-3,
            seq * 1_000_000,
            Some(&frame(seq, &s, true, 10.0)),
            &mut ev,
        );
        seq += 1;
        c.step(
            (1500 + seq) as f64 * 1e-3,
            seq * 1_000_000,
            Some(&frame(seq, &s, true, 10.0)),
            &mut ev,
        );
        assert!(
            c.reference_time_s() > t0 && c.reference_time_s() < t0 + 0.01,
            "{label}"
        );
    }
}

#[test]
fn without_a_handle_configured_no_hand_is_needed() {
    let s = Scenario::builtin("default").unwrap();
    assert!(s.safety.handle.is_none());
    let mut c = ControllerCycle::from_scenario(&s).unwrap();
    let mut ev = EventLog::with_capacity(8);
    for k in 1..100u64 {
        c.step(
            k as f64 * 1e-3,
            k * 1_000_000,
            Some(&frame(k, &s, false, 0.0)),
            &mut ev,
        );
    }
    assert!(c.reference_time_s() > 0.09);
    assert!(ev.events().is_empty());
}

#[test]
fn a_latched_limit_fault_holds_where_the_arm_was_then_brakes() {
    let mut s = Scenario::builtin("default").unwrap();
    s.safety.limits = Default::default();
    s.safety.limits.tau_max = Some([0.05, 0.05]);
    s.safety.hold_before_brake_s = 0.1;
    let mut c = ControllerCycle::from_scenario(&s).unwrap();
    let mut ev = EventLog::with_capacity(16);
    let mut fault_at = None;
    let mut held = 0;
    let mut q = s.plant.initial_q;
    for k in 1..3000u64 {
        q[0] -= 2e-4; // a plant falling behind the ellipse: the law asks for more and more torque
        let mut f = frame(k, &s, false, 0.0);
        f.q = q;
        let out = c.step(k as f64 * 1e-3, k * 1_000_000, Some(&f), &mut ev);
        if c.fault().is_some() {
            let t0 = *fault_at.get_or_insert(k);
            if k - t0 < 100 {
                assert_eq!(
                    out.flags & command_flags::ENABLE,
                    command_flags::ENABLE,
                    "cycle {k}: the hold is active"
                );
                assert!(
                    out.tau.iter().all(|t| t.abs() <= 0.05),
                    "cycle {k}: hold torque above the limit"
                );
                held += 1;
            } else {
                assert_eq!(
                    out.flags & command_flags::BRAKE,
                    command_flags::BRAKE,
                    "cycle {k}: brakes after the hold"
                );
                assert_eq!(out.tau, arm_model::Vec2::zeros());
            }
        }
    }
    assert!(fault_at.is_some(), "the torque limit never tripped");
    assert_eq!(held, 100, "0.1 s of hold at 1 kHz");
    assert_eq!(ev.events()[0].kind, "limit_exceeded");
}
