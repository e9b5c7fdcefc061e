//! A plain joint-space hold and homing law (no paper's: what a real arm needs to start from
//! rest). It holds the joints at the pose measured when it starts and, if `[law] home` is
//! set, moves them there along a straight joint-space line at a bounded joint speed (a
//! trapezoidal speed profile), then holds home. The torque is a joint PD with the nominal
//! model's gravity, Coriolis and damping compensated:
//! tau = M(q) (q_r'' + k_p (q_r − q) + k_d (q_r' − q')) + C(q, q') q' + b q' + G(q).

use crate::laws::{Command, ControlLaw, Demand, LawContext, LawError, Measurement};
use crate::trajectory::Reference;
use arm_model::{Arm, Vec2};
use scenarios::checks::{all_finite, positive};
use scenarios::{Scenario, ScenarioError};
use serde::{Deserialize, Serialize};

/// `[law]` of `law = "hold"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoldConfig {
    /// k_p (1/s^2).
    pub kp: f64,
    /// k_d (1/s).
    pub kd: f64,
    /// The home pose (rad, frame A); absent: hold where the arm starts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home: Option<[f64; 2]>,
    /// The largest joint speed on the way home (rad/s).
    pub max_speed_rad_s: f64,
    /// The largest joint acceleration on the way home (rad/s^2).
    pub max_accel_rad_s2: f64,
}

impl HoldConfig {
    /// Checks the gains, the home pose and the speed bounds.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        positive(file, "law.kp", self.kp, "(1/s^2)")?;
        positive(file, "law.kd", self.kd, "(1/s)")?;
        if let Some(h) = self.home {
            all_finite(file, "law.home", &h, "rad")?;
        }
        positive(file, "law.max_speed_rad_s", self.max_speed_rad_s, "rad/s")?;
        positive(file, "law.max_accel_rad_s2", self.max_accel_rad_s2, "rad/s^2")
    }
}

/// A straight joint-space move q0 → q1 with a trapezoidal profile of the path parameter
/// s in [0, L], L = max_n |q1_n − q0_n|: every joint moves at |Δq_n| / L of s', so none
/// exceeds the speed or acceleration bound.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Move {
    q0: Vec2,
    dir: Vec2,
    length: f64,
    v: f64,
    a: f64,
}

impl Move {
    fn new(q0: Vec2, q1: Vec2, v_max: f64, a_max: f64) -> Self {
        let d = q1 - q0;
        let length = d[0].abs().max(d[1].abs());
        let dir = if length > 0.0 { d / length } else { Vec2::zeros() };
        // A move too short to reach v_max is a triangle with peak sqrt(a L).
        let v = v_max.min((a_max * length).sqrt());
        Self {
            q0,
            dir,
            length,
            v,
            a: a_max,
        }
    }

    /// (s, s', s'') at time t (s) since the move began.
    fn profile(&self, t: f64) -> (f64, f64, f64) {
        if self.length <= 0.0 || self.v <= 0.0 {
            return (self.length, 0.0, 0.0);
        }
        let t_acc = self.v / self.a;
        let d_acc = 0.5 * self.v * t_acc;
        let t_cruise = (self.length - 2.0 * d_acc) / self.v;
        let t_end = 2.0 * t_acc + t_cruise;
        if t <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if t < t_acc {
            (0.5 * self.a * t * t, self.a * t, self.a)
        } else if t < t_acc + t_cruise {
            (d_acc + self.v * (t - t_acc), self.v, 0.0)
        } else if t < t_end {
            let r = t_end - t;
            (self.length - 0.5 * self.a * r * r, self.a * r, -self.a)
        } else {
            (self.length, 0.0, 0.0)
        }
    }

    /// The joint reference (q, q', q'') at time t since the move began.
    fn sample(&self, t: f64) -> (Vec2, Vec2, Vec2) {
        let (s, ds, dds) = self.profile(t);
        (self.q0 + self.dir * s, self.dir * ds, self.dir * dds)
    }
}

/// The hold / homing law.
#[derive(Debug, Clone)]
pub struct Hold {
    arm: Arm,
    config: HoldConfig,
    /// The move from the pose measured at the first step, and that step's time (s).
    start: Option<(Move, f64)>,
}

impl Hold {
    /// The law of `config` on the controller's nominal `arm`.
    pub fn new(arm: &Arm, config: HoldConfig) -> Self {
        Self {
            arm: arm.clone(),
            config,
            start: None,
        }
    }

    /// The torque that tracks (q_r, q_r', q_r'') from the measured state.
    fn torque(&self, m: &Measurement, q_r: Vec2, dq_r: Vec2, ddq_r: Vec2) -> Vec2 {
        let (q, dq) = (m.q, m.dq);
        let u = ddq_r + self.config.kp * (q_r - q) + self.config.kd * (dq_r - dq);
        self.arm.mass_matrix(q) * u
            + self.arm.coriolis(q, dq)
            + self.arm.damping(dq)
            + self.arm.gravity(q)
    }

    fn command(&self, m: &Measurement, q_r: Vec2, dq_r: Vec2, ddq_r: Vec2) -> Command {
        Command {
            demand: Demand::JointTorque(self.torque(m, q_r, dq_r, ddq_r)),
            pointer: Vec2::zeros(),
            q_ref: q_r,
            x_ref: self.arm.forward(q_r),
        }
    }
}

/// `law = "hold"` from the scenario's `[law]` table, on the nominal `arm`.
pub fn hold(s: &Scenario, arm: &Arm, file: &str) -> Result<Box<dyn ControlLaw>, ScenarioError> {
    let c: HoldConfig = s.law_settings(file)?;
    c.validate(file)?;
    Ok(Box::new(Hold::new(arm, c)))
}

impl ControlLaw for Hold {
    fn name(&self) -> &'static str {
        "hold"
    }

    fn describe(&self) -> String {
        match self.config.home {
            Some(h) => format!(
                "hold(home [{}, {}] rad at <= {} rad/s)",
                h[0], h[1], self.config.max_speed_rad_s
            ),
            None => "hold(the pose at start)".to_string(),
        }
    }

    fn tracks_reference(&self) -> bool {
        false
    }

    fn step(
        &mut self,
        m: &Measurement,
        _reference: Option<&Reference>,
        _dt: f64,
        _ctx: &mut LawContext<'_>,
    ) -> Result<Command, LawError> {
        let c = &self.config;
        let (path, t0) = *self.start.get_or_insert_with(|| {
            let home = c.home.map(|h| Vec2::new(h[0], h[1])).unwrap_or(m.q);
            (
                Move::new(m.q, home, c.max_speed_rad_s, c.max_accel_rad_s2),
                m.t_s,
            )
        });
        let (q_r, dq_r, ddq_r) = path.sample(m.t_s - t0);
        Ok(self.command(m, q_r, dq_r, ddq_r))
    }

    /// A hold law holds at `q_hold` in the safe stop too (the joint PD, at rest).
    fn hold_at(
        &mut self,
        m: &Measurement,
        q_hold: Vec2,
        _dt: f64,
        _ctx: &mut LawContext<'_>,
    ) -> Result<Command, LawError> {
        Ok(self.command(m, q_hold, Vec2::zeros(), Vec2::zeros()))
    }

    fn reset(&mut self) {
        self.start = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arm_model::{ArmParams, ArmState};
    use armloop_rt::EventLog;

    fn arm(name: &str) -> Arm {
        Arm::new(&ArmParams::from_toml_str(scenarios::builtin_arm(name).unwrap(), name).unwrap())
    }

    fn config(home: Option<[f64; 2]>) -> HoldConfig {
        HoldConfig {
            kp: 400.0,
            kd: 40.0,
            home,
            max_speed_rad_s: 0.5,
            max_accel_rad_s2: 2.0,
        }
    }

    /// Runs `law` on the exact plant `arm` from `q0` at rest for `seconds` at 1 kHz; returns
    /// every state.
    fn run(law: &mut Hold, arm: &Arm, q0: Vec2, seconds: f64) -> Vec<ArmState> {
        let mut events = EventLog::with_capacity(16);
        let mut s = ArmState {
            q: q0,
            dq: Vec2::zeros(),
        };
        let dt = 1e-3;
        let mut out = vec![s];
        for k in 0..(seconds / dt) as usize {
            let m = Measurement {
                t_s: k as f64 * dt,
                q: s.q,
                dq: s.dq,
                tau_act: Vec2::zeros(),
                motor_current: [0.0; 4],
                handle_force: Vec2::zeros(),
                deadman_closed: false,
            };
            let mut ctx = LawContext::new(0, &mut events);
            let Demand::JointTorque(tau) = law.step(&m, None, dt, &mut ctx).unwrap().demand else {
                panic!("the hold law commands joint torques")
            };
            s = arm.integrate(s, tau, dt, 10);
            out.push(s);
        }
        out
    }

    #[test]
    fn it_holds_the_start_pose_against_gravity() {
        // The Suresh arm hangs in gravity (9.8 m/s^2); without compensation it would fall.
        let arm = arm("suresh");
        let q0 = Vec2::new(-0.3, 0.8);
        let mut law = Hold::new(&arm, config(None));
        let states = run(&mut law, &arm, q0, 2.0);
        let tip0 = arm.forward(q0);
        let worst = states
            .iter()
            .map(|s| (arm.forward(s.q) - tip0).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "the tip drifted {worst} m");
    }

    #[test]
    fn it_reaches_home_without_exceeding_the_speed_bound() {
        let arm = arm("microbox");
        let q0 = Vec2::new(0.0, 0.5);
        let home = [0.6, 1.2];
        let mut law = Hold::new(&arm, config(Some(home)));
        let states = run(&mut law, &arm, q0, 4.0);
        let last = states.last().unwrap();
        assert!(
            (last.q - Vec2::new(home[0], home[1])).norm() < 1e-4,
            "{:?}",
            last.q
        );
        // The reference is bounded by 0.5 rad/s; the tracking PD follows it within a margin.
        let fastest = states
            .iter()
            .map(|s| s.dq[0].abs().max(s.dq[1].abs()))
            .fold(0.0, f64::max);
        assert!(fastest <= 0.5 * 1.02, "{fastest} rad/s");
        assert!(fastest > 0.45, "it cruised at the bound: {fastest} rad/s");
    }

    #[test]
    fn the_profile_respects_its_bounds_and_ends_at_rest() {
        let mv = Move::new(Vec2::zeros(), Vec2::new(1.0, -0.25), 0.5, 2.0);
        let mut last = Vec2::zeros();
        for k in 0..4000 {
            let (q, dq, ddq) = mv.sample(k as f64 * 1e-3);
            assert!(dq[0].abs() <= 0.5 + 1e-12 && dq[1].abs() <= 0.5 + 1e-12);
            assert!(ddq[0].abs() <= 2.0 + 1e-12);
            last = q;
        }
        assert!((last - Vec2::new(1.0, -0.25)).norm() < 1e-12);
        // A short move is a triangle that never reaches the speed bound.
        let short = Move::new(Vec2::zeros(), Vec2::new(0.01, 0.0), 0.5, 2.0);
        assert!(short.v < 0.5 && (short.v - (2.0f64 * 0.01).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn through_the_real_cycle_it_holds_then_goes_home() {
        let s = Scenario::builtin("hold-home").unwrap();
        let mut cycle = crate::ControllerCycle::from_scenario(&s).unwrap();
        let arm = Arm::new(&s.arm);
        let mut events = EventLog::with_capacity(64);
        let mut st = ArmState {
            q: Vec2::new(s.plant.initial_q[0], s.plant.initial_q[1]),
            dq: Vec2::zeros(),
        };
        let period_ns = s.timing.period_ns();
        let dt = period_ns as f64 * 1e-9;
        let mut frame = ipc_types::SensorFrame::zeroed();
        for k in 0..(4.0 / dt) as u64 {
            frame.header.sequence = k + 1;
            frame.header.sample_time_ns = 1_000_000_000 + k * period_ns;
            frame.q = [st.q[0], st.q[1]];
            frame.status = ipc_types::sensor_status::HAS_VELOCITY;
            frame.dq = [st.dq[0], st.dq[1]];
            let out = cycle.step(k as f64 * dt, frame.header.sample_time_ns, Some(&frame), &mut events);
            assert_eq!(out.flags & ipc_types::command_flags::BRAKE, 0, "cycle {k} braked");
            st = arm.integrate(st, out.tau, dt, 10);
        }
        let home = Scenario::builtin("hold-home").unwrap().law["home"].clone();
        let home: [f64; 2] = home.try_into().unwrap();
        assert!(
            (st.q - Vec2::new(home[0], home[1])).norm() < 2e-3,
            "{:?} vs {home:?}",
            st.q
        );
        assert_eq!(cycle.law_name(), "hold");
    }
}
