//! Scenario limits every law passes through: joint position, joint velocity, the demand and
//! tip tracking error. The first violation latches `limit_exceeded` with its reason; a joint
//! angle, velocity or tracking error that is not a finite number is always a violation. The
//! demand is checked as the law made it: joint torques against `tau_max`; worm motor torques
//! (000) must be finite and within `motor_torque_max` (`tau_max` is a joint torque: it does
//! not apply to a torque at the worm).

use crate::laws::Demand;
use arm_model::Vec2;
use armloop_rt::{Event, EventLog};

/// The limits (`None` = not checked).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    /// Lowest joint angles (rad).
    pub q_min: Option<[f64; 2]>,
    /// Highest joint angles (rad).
    pub q_max: Option<[f64; 2]>,
    /// Largest |q'| per joint (rad/s).
    pub dq_max: Option<[f64; 2]>,
    /// Largest |tau| commanded per joint (N m).
    pub tau_max: Option<[f64; 2]>,
    /// Largest |torque| commanded to any worm motor (N m at the worm).
    pub motor_torque_max: Option<f64>,
    /// Largest tip tracking error |x_ref − x| (m).
    pub tracking_error_max_m: Option<f64>,
}

/// Checks [`Limits`] each cycle, allocation-free.
#[derive(Debug, Clone)]
pub struct LimitWatch {
    limits: Limits,
    fault: Option<&'static str>,
}

impl LimitWatch {
    /// A watch over `limits`.
    pub fn new(limits: Limits) -> Self {
        Self {
            limits,
            fault: None,
        }
    }

    /// The latched violation, if any.
    pub fn fault(&self) -> Option<&'static str> {
        self.fault
    }

    fn violation(
        &self,
        q: Vec2,
        dq: Vec2,
        demand: &Demand,
        tracking_error_m: f64,
    ) -> Option<(&'static str, f64)> {
        let l = &self.limits;
        let tau = match demand {
            Demand::JointTorque(tau) => Some(*tau),
            Demand::MotorTorque(m) => {
                if let Some(v) = m.iter().find(|v| !v.is_finite()) {
                    return Some(("motor torque command not finite (N m)", *v));
                }
                if let Some(max) = l.motor_torque_max {
                    if let Some(v) = m.iter().find(|v| v.abs() > max) {
                        return Some(("motor torque command above motor_torque_max (N m)", *v));
                    }
                }
                None
            }
        };
        // A comparison with NaN is false either way, so `q < q_min` cannot catch it: a
        // measurement or error that is no number is a violation whatever limits are set (the
        // arm's state is unknown, so no limit can be judged kept).
        for i in 0..2 {
            if !q[i].is_finite() {
                return Some((
                    [
                        "joint 1 angle not finite (rad)",
                        "joint 2 angle not finite (rad)",
                    ][i],
                    q[i],
                ));
            }
            if !dq[i].is_finite() {
                return Some((
                    [
                        "joint 1 velocity not finite (rad/s)",
                        "joint 2 velocity not finite (rad/s)",
                    ][i],
                    dq[i],
                ));
            }
        }
        if !tracking_error_m.is_finite() {
            return Some(("tracking error not finite (m)", tracking_error_m));
        }
        for i in 0..2 {
            if let Some(min) = l.q_min {
                if q[i] < min[i] {
                    return Some((
                        ["joint 1 below q_min (rad)", "joint 2 below q_min (rad)"][i],
                        q[i],
                    ));
                }
            }
            if let Some(max) = l.q_max {
                if q[i] > max[i] {
                    return Some((
                        ["joint 1 above q_max (rad)", "joint 2 above q_max (rad)"][i],
                        q[i],
                    ));
                }
            }
            if let Some(max) = l.dq_max {
                if dq[i].abs() > max[i] {
                    return Some((
                        [
                            "joint 1 faster than dq_max (rad/s)",
                            "joint 2 faster than dq_max (rad/s)",
                        ][i],
                        dq[i],
                    ));
                }
            }
            if let (Some(max), Some(tau)) = (l.tau_max, tau) {
                // NaN compares false either way: a NaN torque is a violation too.
                if tau[i].is_nan() || tau[i].abs() > max[i] {
                    return Some((
                        [
                            "joint 1 torque command above tau_max (N m)",
                            "joint 2 torque command above tau_max (N m)",
                        ][i],
                        tau[i],
                    ));
                }
            }
        }
        if let Some(max) = l.tracking_error_max_m {
            if tracking_error_m > max {
                return Some((
                    "tracking error above tracking_error_max_m (m)",
                    tracking_error_m,
                ));
            }
        }
        None
    }

    /// Checks one cycle's measured state, commanded joint torque and tracking error; returns
    /// true if a limit is (or was) exceeded.
    pub fn check(
        &mut self,
        q: Vec2,
        dq: Vec2,
        tau: Vec2,
        tracking_error_m: f64,
        now_ns: u64,
        events: &mut EventLog,
    ) -> bool {
        self.check_demand(
            q,
            dq,
            &Demand::JointTorque(tau),
            tracking_error_m,
            now_ns,
            events,
        )
    }

    /// Latches a violation found outside [`Limits`] (the watchdog's held-reference check),
    /// unless one is latched already.
    pub fn latch(&mut self, reason: &'static str, value: f64, now_ns: u64, events: &mut EventLog) {
        if self.fault.is_some() {
            return;
        }
        self.fault = Some(reason);
        events.push(Event {
            t_ns: now_ns,
            source: armloop_rt::EventSource::Controller,
            kind: armloop_rt::Fault::LimitExceeded.into(),
            reason,
            value,
        });
    }

    /// [`LimitWatch::check`] for any demand.
    pub fn check_demand(
        &mut self,
        q: Vec2,
        dq: Vec2,
        demand: &Demand,
        tracking_error_m: f64,
        now_ns: u64,
        events: &mut EventLog,
    ) -> bool {
        if self.fault.is_some() {
            return true;
        }
        if let Some((reason, value)) = self.violation(q, dq, demand, tracking_error_m) {
            self.fault = Some(reason);
            events.push(Event {
                t_ns: now_ns,
                source: armloop_rt::EventSource::Controller,
                kind: armloop_rt::Fault::LimitExceeded.into(),
                reason,
                value,
            });
            return true;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_motor_torque_over_motor_torque_max_latches() {
        let mut w = LimitWatch::new(Limits {
            motor_torque_max: Some(4.5),
            ..Limits::default()
        });
        let mut ev = EventLog::with_capacity(4);
        let (q, dq) = (Vec2::zeros(), Vec2::zeros());
        let demand = |m| Demand::MotorTorque([0.0, 0.0, m, 0.0]);
        assert!(!w.check_demand(q, dq, &demand(-4.5), 0.0, 1, &mut ev));
        assert!(w.check_demand(q, dq, &demand(-4.6), 0.0, 2, &mut ev));
        assert_eq!(
            ev.events()[0].reason,
            "motor torque command above motor_torque_max (N m)"
        );
    }

    #[test]
    fn a_motor_torque_demand_is_checked_for_finiteness_not_against_tau_max() {
        let mut w = LimitWatch::new(Limits {
            tau_max: Some([1.0, 1.0]),
            ..Limits::default()
        });
        let mut ev = EventLog::with_capacity(4);
        let (q, dq) = (Vec2::zeros(), Vec2::zeros());
        assert!(!w.check_demand(
            q,
            dq,
            &Demand::MotorTorque([2.0, -2.0, 0.1, 0.0]),
            0.0,
            1,
            &mut ev
        ));
        assert!(w.check_demand(
            q,
            dq,
            &Demand::MotorTorque([0.0, f64::NAN, 0.0, 0.0]),
            0.0,
            2,
            &mut ev
        ));
        assert_eq!(
            ev.events()[0].reason,
            "motor torque command not finite (N m)"
        );
    }

    fn limits() -> Limits {
        Limits {
            q_min: Some([-3.0, -0.1]),
            q_max: Some([3.0, 2.5]),
            dq_max: Some([10.0, 10.0]),
            tau_max: Some([1.0, 0.5]),
            motor_torque_max: None,
            tracking_error_max_m: Some(0.01),
        }
    }

    #[test]
    fn within_limits_nothing_happens() {
        let (mut w, mut ev) = (LimitWatch::new(limits()), EventLog::with_capacity(4));
        assert!(!w.check(
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, -1.0),
            Vec2::new(0.5, -0.4),
            0.001,
            0,
            &mut ev
        ));
        assert!(ev.events().is_empty());
    }

    #[test]
    fn each_limit_latches_with_its_reason() {
        let cases = [
            (
                Vec2::new(0.0, -0.2),
                Vec2::zeros(),
                Vec2::zeros(),
                0.0,
                "joint 2 below q_min (rad)",
            ),
            (
                Vec2::new(3.1, 1.0),
                Vec2::zeros(),
                Vec2::zeros(),
                0.0,
                "joint 1 above q_max (rad)",
            ),
            (
                Vec2::new(0.0, 1.0),
                Vec2::new(0.0, -11.0),
                Vec2::zeros(),
                0.0,
                "joint 2 faster than dq_max (rad/s)",
            ),
            (
                Vec2::new(0.0, 1.0),
                Vec2::zeros(),
                Vec2::new(-1.5, 0.0),
                0.0,
                "joint 1 torque command above tau_max (N m)",
            ),
            (
                Vec2::new(0.0, 1.0),
                Vec2::zeros(),
                Vec2::new(f64::NAN, 0.0),
                0.0,
                "joint 1 torque command above tau_max (N m)",
            ),
            (
                Vec2::new(0.0, 1.0),
                Vec2::zeros(),
                Vec2::zeros(),
                0.02,
                "tracking error above tracking_error_max_m (m)",
            ),
        ];
        for (q, dq, tau, e, reason) in cases {
            let (mut w, mut ev) = (LimitWatch::new(limits()), EventLog::with_capacity(4));
            assert!(w.check(q, dq, tau, e, 7, &mut ev), "{reason}");
            assert_eq!(ev.events()[0].kind, "limit_exceeded");
            assert_eq!(ev.events()[0].reason, reason);
            assert!(
                w.check(
                    Vec2::new(0.0, 1.0),
                    Vec2::zeros(),
                    Vec2::zeros(),
                    0.0,
                    8,
                    &mut ev
                ),
                "latched"
            );
        }
    }

    #[test]
    fn f19_nan_in_q_dq_or_tracking_error_latches_limit_exceeded() {
        // NaN compares false with every bound: each must still latch, with or without
        // the matching limit set (a measurement that is no number cannot be judged safe).
        let nan = f64::NAN;
        for (with_limits, q, dq, e) in [
            (true, Vec2::new(nan, 1.0), Vec2::zeros(), 0.0),
            (true, Vec2::new(0.0, nan), Vec2::zeros(), 0.0),
            (true, Vec2::new(0.0, 1.0), Vec2::new(nan, 0.0), 0.0),
            (true, Vec2::new(0.0, 1.0), Vec2::new(0.0, nan), 0.0),
            (true, Vec2::new(0.0, 1.0), Vec2::zeros(), nan),
            (false, Vec2::new(nan, 1.0), Vec2::zeros(), 0.0),
            (false, Vec2::new(0.0, 1.0), Vec2::new(0.0, nan), 0.0),
            (false, Vec2::new(0.0, 1.0), Vec2::zeros(), nan),
        ] {
            let l = if with_limits {
                limits()
            } else {
                Limits::default()
            };
            let (mut w, mut ev) = (LimitWatch::new(l), EventLog::with_capacity(4));
            assert!(
                w.check(q, dq, Vec2::zeros(), e, 1, &mut ev),
                "NaN passed the limit checks (limits set: {with_limits}): q {q:?} dq {dq:?} e {e}"
            );
            assert_eq!(ev.events()[0].kind, "limit_exceeded");
        }
    }

    #[test]
    fn absent_limits_are_not_checked() {
        let (mut w, mut ev) = (
            LimitWatch::new(Limits::default()),
            EventLog::with_capacity(4),
        );
        assert!(!w.check(
            Vec2::new(100.0, -100.0),
            Vec2::new(1e3, 1e3),
            Vec2::new(1e3, 1e3),
            1.0,
            0,
            &mut ev
        ));
    }
}
