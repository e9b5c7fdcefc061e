//! Backlash-cancelling mode selection and the computed-torque PID laws of 000 Sec. 3 and 5,
//! eqs. (14)-(21) (subscripts of (18) and (20) corrected per errata 000-2 and 000-3: each
//! joint's law uses its own other motor), plus the single-worm baseline law.
//!
//! For motion toward +theta (the paper's "clockwise") beta leads (beta-unwinding: beta is
//! torque-controlled by eq. (16)/(20), alpha follows on a constant command); toward -theta
//! alpha leads (eq. (14)/(18)) and beta follows. The mode comes from the sign of the desired
//! motion (SEEDS-SPEC §1.2 (d)). Safety by construction: the leading worm's torque is kept
//! in the direction of motion (a self-locking worm turned the other way would drive the
//! wheel backwards) and the follower only pushes that way too, so a joint can only move in
//! its mode's direction or stand still; holding means the leading worm gets no torque and
//! self-locks.

use super::worm_model::WormJointModel;
use super::config::UnwindingGains;

/// Which worm leads a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// theta' < 0: alpha leads, beta follows.
    AlphaUnwinding,
    /// theta' > 0: beta leads, alpha follows.
    BetaUnwinding,
}

impl Mode {
    /// The mode for a motion of sign `sign` (keeps `previous` for 0).
    pub fn for_direction(sign: f64, previous: Mode) -> Mode {
        if sign > 0.0 {
            Mode::BetaUnwinding
        } else if sign < 0.0 {
            Mode::AlphaUnwinding
        } else {
            previous
        }
    }

    /// +1 for beta-unwinding, -1 for alpha-unwinding.
    pub fn sign(self) -> f64 {
        match self {
            Mode::BetaUnwinding => 1.0,
            Mode::AlphaUnwinding => -1.0,
        }
    }
}

/// What one joint must do this cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointDemand {
    /// th_d (rad).
    pub q: f64,
    /// th_d' (rad/s).
    pub dq: f64,
    /// th_d'' (rad/s^2).
    pub ddq: f64,
    /// False: hold (the path stands still), the leading worm self-locks.
    pub moving: bool,
}

/// What the controller measured for one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMeasurement {
    /// th (rad), from the encoder.
    pub q: f64,
    /// th' (rad/s), estimated.
    pub dq: f64,
    /// tau_act (N m), from the strain gauges.
    pub tau_act: f64,
    /// Motor torques (alpha, beta) from the armature currents (N m).
    pub motor: [f64; 2],
}

/// The torque commands of one joint and how they came about.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointCommand {
    /// (alpha, beta) motor torques (N m); beta is 0 for a single worm.
    pub motor: [f64; 2],
    /// The mode used.
    pub mode: Mode,
    /// The leading torque was clamped (direction or limit).
    pub clamped: bool,
}

/// How the law drives the worms beyond the paper's equations (every one an ASSUMPTION).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnwindingSettings {
    /// The following worm's constant command (N m), signed by the direction of motion.
    pub follow_torque: f64,
    /// The following worm's command ramps to its constant over this time (s) after a mode
    /// change or start-up, so it closes on the wheel without a blow that a self-locking worm
    /// would freeze in as a squeeze.
    pub follow_ramp_s: f64,
    /// Limit on every motor torque (N m).
    pub max_torque: f64,
    /// The single-worm baseline law.
    pub single_worm: bool,
}

/// The per-joint PID states and settings.
#[derive(Debug, Clone, PartialEq)]
pub struct UnwindingLaw {
    model: WormJointModel,
    alpha: UnwindingGains,
    beta: UnwindingGains,
    set: UnwindingSettings,
    integral: [f64; 2],
    mode: [Mode; 2],
    follow: [f64; 2],
}

impl UnwindingLaw {
    /// The law on `model` with the gains of both modes.
    pub fn new(
        model: WormJointModel,
        alpha: UnwindingGains,
        beta: UnwindingGains,
        set: UnwindingSettings,
    ) -> Self {
        Self {
            model,
            alpha,
            beta,
            set,
            integral: [0.0; 2],
            mode: [Mode::BetaUnwinding; 2],
            follow: [0.0; 2],
        }
    }

    /// The law of 000's guided-motion table `c` (its model, gains and worm settings); one worm
    /// per joint if `single_worm` (the baseline rig).
    pub fn from_config(c: &super::ReedmanConfig, single_worm: bool) -> Self {
        Self::new(
            WormJointModel::new(&c.model),
            c.alpha.clone(),
            c.beta.clone(),
            UnwindingSettings {
                follow_torque: c.follow_torque,
                follow_ramp_s: c.follow_ramp_s,
                max_torque: c.max_motor_torque,
                single_worm,
            },
        )
    }

    /// Each joint's current mode.
    pub fn modes(&self) -> [Mode; 2] {
        self.mode
    }

    /// The commands of joint `n` (0 or 1) for motion sign `sign` over a cycle of `dt` (s).
    pub fn joint(
        &mut self,
        n: usize,
        sign: f64,
        d: &JointDemand,
        m: &JointMeasurement,
        dt: f64,
    ) -> JointCommand {
        let n = n.min(1);
        let mode = Mode::for_direction(sign, self.mode[n]);
        if mode != self.mode[n] {
            // The other worm follows now: its command starts from zero.
            self.follow[n] = 0.0;
        }
        self.mode[n] = mode;
        let s = mode.sign();
        let step = if self.set.follow_ramp_s > 0.0 {
            self.set.follow_torque * dt / self.set.follow_ramp_s
        } else {
            self.set.follow_torque
        };
        self.follow[n] = (self.follow[n] + step).min(self.set.follow_torque);
        let g = match mode {
            Mode::AlphaUnwinding => &self.alpha,
            Mode::BetaUnwinding => &self.beta,
        };
        let e = d.q - m.q;
        let de = d.dq - m.dq;
        // 000 eqs. (15), (17), (19), (21): u = K_p e + K_v e' + K_i int(e dt).
        let u = g.kp[n] * e + g.kv[n] * de + g.ki[n] * (self.integral[n] + e * dt);
        let accel = d.ddq + u;
        let follow = s * self.follow[n];
        if !d.moving {
            // Hold: the leading worm self-locks, the follower keeps the wheel clamped.
            let motor = if self.set.single_worm {
                [0.0, 0.0]
            } else {
                Self::place(mode, 0.0, follow)
            };
            return JointCommand {
                motor,
                mode,
                clamped: false,
            };
        }
        // The friction regime of eqs. (6)-(7) from the measured rate, the sign from the mode
        // (erratum 000-13).
        let rate = m.dq;
        let leader = if self.set.single_worm {
            // The baseline: one worm, unwound by the user's push (no follower, no other motor).
            let t = self.model.single_terms(rate);
            (t.j_eff * accel + t.c_eff * m.dq - m.tau_act) / t.b
        } else {
            let t = self.model.dual_terms(rate, s);
            match mode {
                // 000 eq. (14) / (18), corrected per 000-2: the follower's measured torque is
                // this joint's own beta motor.
                Mode::AlphaUnwinding => {
                    (t.j_eff * accel + t.c_eff * m.dq - t.b_b * m.motor[1] - m.tau_act) / t.b_a
                }
                // 000 eq. (16) / (20), corrected per 000-3: this joint's own alpha motor.
                Mode::BetaUnwinding => {
                    (t.j_eff * accel + t.c_eff * m.dq - t.b_a * m.motor[0] - m.tau_act) / t.b_b
                }
            }
        };
        let limited = if leader.is_finite() {
            s * (s * leader).clamp(0.0, self.set.max_torque)
        } else {
            0.0
        };
        let clamped = limited != leader;
        if !clamped {
            self.integral[n] += e * dt;
        }
        let motor = if self.set.single_worm {
            [limited, 0.0]
        } else {
            Self::place(mode, limited, follow)
        };
        JointCommand {
            motor,
            mode,
            clamped,
        }
    }

    fn place(mode: Mode, leader: f64, follower: f64) -> [f64; 2] {
        match mode {
            Mode::AlphaUnwinding => [leader, follower],
            Mode::BetaUnwinding => [follower, leader],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::worm_model::tests::table3;
    use super::*;

    fn gains() -> UnwindingGains {
        UnwindingGains {
            kp: [300.0, 300.0],
            kv: [30.0, 30.0],
            ki: [1000.0, 1000.0],
        }
    }

    fn law(single: bool) -> UnwindingLaw {
        let set = UnwindingSettings {
            follow_torque: 0.1,
            follow_ramp_s: 0.0,
            max_torque: 2.0,
            single_worm: single,
        };
        UnwindingLaw::new(WormJointModel::new(&table3()), gains(), gains(), set)
    }

    /// The joint acceleration eq. (11) predicts for motor torques `tau` on the model.
    fn model_acc(model: &WormJointModel, sign: f64, tau: [f64; 2], m: &JointMeasurement) -> f64 {
        let t = model.dual_terms(m.dq, sign);
        (t.b_a * tau[0] + t.b_b * tau[1] + m.tau_act - t.c_eff * m.dq) / t.j_eff
    }

    #[test]
    fn on_the_model_each_mode_gives_the_desired_acceleration_plus_u() {
        // 000 eq. (13): with an exact model th'' = th_d'' + u (SEEDS-SPEC §1.2 (e)).
        let model = WormJointModel::new(&table3());
        for (sign, follower) in [(1.0, [0.1, 0.0]), (-1.0, [0.0, -0.1])] {
            let mut l = law(false);
            let d = JointDemand {
                q: 0.5 + 2e-4 * sign,
                dq: 0.02 * sign,
                ddq: 0.01 * sign,
                moving: true,
            };
            let m = JointMeasurement {
                q: 0.5,
                dq: 0.018 * sign,
                tau_act: 6.0 * sign,
                motor: follower,
            };
            let c = l.joint(1, sign, &d, &m, 1e-3);
            assert!(!c.clamped, "{c:?}");
            // The follower's torque is what was measured; the leader's is the law's.
            let tau = match c.mode {
                Mode::BetaUnwinding => [m.motor[0], c.motor[1]],
                Mode::AlphaUnwinding => [c.motor[0], m.motor[1]],
            };
            let e = d.q - m.q;
            let u = 300.0 * e + 30.0 * (d.dq - m.dq) + 1000.0 * e * 1e-3;
            let acc = model_acc(&model, sign, tau, &m);
            assert!(
                (acc - (d.ddq + u)).abs() < 1e-9,
                "{sign}: {acc} vs {}",
                d.ddq + u
            );
            assert_eq!(c.mode.sign(), sign);
            // The follower is on its constant command in the direction of motion.
            let f = if sign > 0.0 { c.motor[0] } else { c.motor[1] };
            assert_eq!(f, 0.1 * sign);
        }
    }

    #[test]
    fn the_leader_never_turns_against_the_motion_and_holds_locked() {
        let mut l = law(false);
        // Far ahead of the reference: the law would want beta to drive the wheel back.
        let d = JointDemand {
            q: 0.5,
            dq: 0.0,
            ddq: 0.0,
            moving: true,
        };
        let m = JointMeasurement {
            q: 0.51,
            dq: 0.05,
            tau_act: 3.0,
            motor: [0.1, 0.0],
        };
        let c = l.joint(0, 1.0, &d, &m, 1e-3);
        assert!(c.clamped && c.motor[1] == 0.0 && c.motor[0] == 0.1, "{c:?}");
        let hold = JointDemand { moving: false, ..d };
        let c = l.joint(0, -1.0, &hold, &m, 1e-3);
        assert_eq!(c.motor, [0.0, -0.1]);
        assert_eq!(c.mode, Mode::AlphaUnwinding);
        let mut s = law(true);
        assert_eq!(s.joint(0, 1.0, &hold, &m, 1e-3).motor, [0.0, 0.0]);
    }

    #[test]
    fn the_single_worm_law_drives_one_worm_in_the_direction_of_motion() {
        let mut l = law(true);
        let d = JointDemand {
            q: 0.5001,
            dq: 0.02,
            ddq: 0.0,
            moving: true,
        };
        let m = JointMeasurement {
            q: 0.5,
            dq: 0.02,
            tau_act: 5.0,
            motor: [0.0, 0.0],
        };
        let c = l.joint(0, 1.0, &d, &m, 1e-3);
        assert!(c.motor[0] > 0.0 && c.motor[1] == 0.0, "{c:?}");
        let c = l.joint(
            0,
            -1.0,
            &JointDemand { dq: -0.02, ..d },
            &JointMeasurement {
                dq: -0.02,
                tau_act: -5.0,
                ..m
            },
            1e-3,
        );
        assert!(c.motor[0] <= 0.0, "{c:?}");
    }
}
