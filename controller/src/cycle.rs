//! One controller cycle as plain logic: sensor frame in, command out. The daemon's loop and
//! the offline simulator both run exactly this; it allocates nothing. The cycle holds the law
//! as a [`ControlLaw`] built at start and knows none by name: the law's demand, its stop
//! policy and whether it watches the handle are the law's declarations. Only fresh frames
//! move the reference and step the law; the controlled stop after a fault is closed-loop on
//! them and brakes as soon as the sensor watchdog stops trusting them.

use crate::actuator::Actuator;
use crate::deadline::DeadlinePolicy;
use crate::laws::{Command, ControlLaw, Demand, LawContext, LawError, Measurement, StopPolicy};
use crate::limits::Limits;
use crate::plan::Plan;
use crate::safety::{SensorVerdict, SensorWatchdog, MAX_SAMPLE_AGE_PERIODS};
use crate::trajectory::Reference;
use crate::trajectory::Trajectory;
use crate::velocity::VelocityEstimator;
use crate::watchdog::{HandleLimits, LawCheck, Permission, Watchdog, WatchdogConfig};
use arm_model::{Arm, Vec2};
use armloop_rt::{Event, EventLog, Fault};
use ipc_types::{sensor_status, SensorFrame};
use scenarios::{Scenario, ScenarioError};

pub use crate::cycle_output::CycleOutput;

/// The controller's state across cycles.
#[derive(Debug)]
pub struct ControllerCycle {
    arm: Arm,
    law: Box<dyn ControlLaw>,
    trajectory: Option<Trajectory>,
    actuator: Actuator,
    estimator: VelocityEstimator,
    watchdog: Watchdog,
    period_s: f64,
    /// Reference time: advances only while the watchdog lets the arm move, so a hold
    /// (dead-man's handle) freezes the reference where it is.
    ref_time_s: f64,
    last_t_s: Option<f64>,
    /// Controlled stop: how long a fault holds before it brakes, and where it holds.
    hold_before_brake_s: f64,
    tau_max: Option<[f64; 2]>,
    fault_hold: Option<(f64, Vec2)>,
    /// The last command decided on a fresh frame while running (repeated without one).
    last_out: Option<CycleOutput>,
    /// The last hold command of the controlled stop (repeated without a fresh frame).
    last_hold: Option<CycleOutput>,
    /// The first fault latched (the report's).
    first_fault: Option<Fault>,
    last: Option<SensorFrame>,
    /// The tip reference of the last command (telemetry when a law without a time
    /// trajectory is not stepped).
    last_x_ref: Vec2,
    law_fault: Option<Fault>,
    /// Service mode: braked and idle (no fault) until a plan is swapped in.
    parked: bool,
    /// The watchdog as it started, for a re-arm (plain data: copying it allocates nothing).
    pristine: Watchdog,
}

impl ControllerCycle {
    /// The controller a scenario describes, its law built by the registry (messages name the
    /// scenario by its name; [`crate::runtime::check_scenario`] names the file).
    pub fn from_scenario(s: &Scenario) -> Result<Self, ScenarioError> {
        let law = crate::laws::build(s, &format!("scenario {}", s.name))?;
        Ok(Self::with_law(s, law))
    }

    /// The controller of scenario `s` running `law` (any [`ControlLaw`], e.g. one defined
    /// outside this crate); the scenario's `controller.law` is not looked at.
    pub fn with_law(s: &Scenario, law: Box<dyn ControlLaw>) -> Self {
        // The watchdog holds on the handle for every law, from the one [safety.handle]; a law
        // that holds on it by itself reports the handle's events, so the watchdog stays quiet.
        let watchdog = watchdog_config(&s.safety, s.timing.period_ns());
        let handle_events = !law.watches_handle();
        let period_ns = s.timing.period_ns();
        let mut checks = Watchdog::new(&watchdog).with_handle_events(handle_events);
        checks
            .sensor_mut()
            .limit_sample_age(MAX_SAMPLE_AGE_PERIODS.saturating_mul(period_ns));
        Self {
            pristine: checks.clone(),
            parked: false,
            law,
            trajectory: s.trajectory.as_ref().and_then(Trajectory::from_config),
            actuator: Actuator::new(&s.controller.actuator),
            estimator: VelocityEstimator::new(&s.controller.velocity),
            watchdog: checks,
            period_s: period_ns as f64 * 1e-9,
            ref_time_s: 0.0,
            last_t_s: None,
            hold_before_brake_s: s.safety.hold_before_brake_s,
            tau_max: s.safety.limits.tau_max,
            fault_hold: None,
            last_out: None,
            last_hold: None,
            first_fault: None,
            arm: Arm::new(&s.arm),
            last: None,
            last_x_ref: Vec2::zeros(),
            law_fault: None,
        }
    }

    /// The time trajectory (`None`: the law follows none).
    pub fn trajectory(&self) -> Option<&Trajectory> {
        self.trajectory.as_ref()
    }

    /// The law.
    pub fn law(&self) -> &dyn ControlLaw {
        self.law.as_ref()
    }

    /// The law's name.
    pub fn law_name(&self) -> &'static str {
        self.law.name()
    }

    /// The law's name with its variant (e.g. which nominal model it uses).
    pub fn law_description(&self) -> String {
        self.law.describe()
    }

    /// The actuator interface's description.
    pub fn actuator_description(&self) -> String {
        self.actuator.describe()
    }

    /// The velocity estimator's description.
    pub fn estimator_name(&self) -> String {
        self.estimator.describe()
    }

    /// Service mode: brake and run no law (no fault) until [`Self::swap_plan`]; the watchdog
    /// goes on judging every frame.
    pub fn park(&mut self) {
        self.parked = true;
    }

    /// True while parked ([`Self::park`]).
    pub fn parked(&self) -> bool {
        self.parked
    }

    /// Service mode, at a cycle boundary: runs `plan` from now on, its reference from t = 0,
    /// and unparks. Moves pointers only (allocation-free); the old law and trajectory are left
    /// in `plan`, to be dropped off the loop.
    pub fn swap_plan(&mut self, plan: &mut Plan) {
        std::mem::swap(&mut self.law, &mut plan.law);
        std::mem::swap(&mut self.trajectory, &mut plan.trajectory);
        self.ref_time_s = 0.0;
        self.parked = false;
    }

    /// Service mode, at a cycle boundary: clears the latched fault (a watchdog as it started,
    /// its rearm grace set for `grace_frames` frames so that the plant's own latched brake is
    /// tolerated until the REARM commands release it). The caller has checked that the cause
    /// is gone; the next plan decides what the arm does.
    pub fn rearm(&mut self, grace_frames: u32) {
        self.watchdog = self.pristine.clone();
        self.watchdog.sensor_mut().expect_rearm(grace_frames);
        self.first_fault = None;
        self.law_fault = None;
        self.fault_hold = None;
        self.last_hold = None;
        self.last_out = None;
    }

    /// The joint angles of the newest frame used and the estimated rates (`None` before any).
    pub fn pose(&self) -> Option<(Vec2, Vec2)> {
        self.last
            .map(|f| (Vec2::new(f.q[0], f.q[1]), self.estimator.estimate()))
    }

    /// The law and trajectory, as a [`Plan`] (a cycle built only to check them, off the loop).
    pub fn into_plan(self) -> Plan {
        Plan {
            law: self.law,
            trajectory: self.trajectory,
        }
    }

    /// Notes every received sensor frame's sequence number (gap counting).
    pub fn observe_sequence(&mut self, sequence: u64) {
        self.watchdog.sensor_mut().observe_sequence(sequence);
    }

    /// The plant process died: latch the fault now (takes effect from this cycle on, a hold
    /// included: the brake).
    pub fn peer_died(&mut self, now_ns: u64, events: &mut EventLog) {
        self.watchdog.sensor_mut().peer_died(now_ns, events);
        self.note_fault();
    }

    /// An explicit re-arm is under way: tolerate the plant's latched brake for `frames` frames.
    pub fn expect_rearm(&mut self, frames: u32) {
        self.watchdog.sensor_mut().expect_rearm(frames);
    }

    /// The operator pressed stop: latch `operator_stop` (a controlled stop, then the brake).
    pub fn operator_stop(&mut self, now_ns: u64, events: &mut EventLog) {
        self.watchdog.operator_stop(now_ns, events);
        self.note_fault();
    }

    /// Takes this cycle's deadline outcome (`skipped` releases before it, `missed` its own
    /// deadline); too many latch `deadline_fault` from the next cycle on.
    pub fn on_deadline(&mut self, skipped: u64, missed: bool, now_ns: u64, events: &mut EventLog) {
        self.watchdog.on_deadline(skipped, missed, now_ns, events);
        self.note_fault();
    }

    /// The sensor watchdog (counts, fault).
    pub fn watchdog(&self) -> &SensorWatchdog {
        self.watchdog.sensor()
    }

    /// The reference time reached (s): the scenario time minus every held moment.
    pub fn reference_time_s(&self) -> f64 {
        self.ref_time_s
    }

    /// The latched fault, if any: the first one latched.
    pub fn latched(&self) -> Option<Fault> {
        self.first_fault
            .or(self.law_fault)
            .or(self.watchdog.fault())
    }

    /// The latched fault's report name, if any ([`Fault::as_str`]).
    pub fn fault(&self) -> Option<&'static str> {
        self.latched().map(Fault::as_str)
    }

    /// Runs one cycle at scenario time `t_s` with the newest frame received (if any).
    ///
    /// Only a fresh frame (new, valid, recently sampled: [`SensorVerdict::Fresh`]) moves
    /// anything: it advances the reference (while the watchdog lets the arm run) and steps the
    /// law or its hold. A cycle without one (nothing arrived, the same frame again, an invalid
    /// or an old one) repeats the last command unchanged, marked not fresh: the drive would
    /// apply that command until the next one anyway (zero-order hold), so repeating it adds no
    /// motion of its own, and neither the reference nor the law's integrators move on data
    /// that did not change. How long that may last is the stale rule's business (then the
    /// brake); before any command, and after a brake, it is the brake.
    pub fn step(
        &mut self,
        t_s: f64,
        now_ns: u64,
        frame: Option<&SensorFrame>,
        events: &mut EventLog,
    ) -> CycleOutput {
        let (verdict, permission) =
            self.watchdog
                .before_law(frame, self.last.as_ref(), now_ns, events);
        let fresh = match frame {
            Some(f) if verdict == SensorVerdict::Fresh => {
                self.take_fresh(f);
                true
            }
            _ => false,
        };
        let dt = self
            .last_t_s
            .map(|last| (t_s - last).max(0.0))
            .unwrap_or(0.0);
        self.last_t_s = Some(t_s);
        // The reference advances only while the arm may move, on a fresh frame; on hold it
        // rests where it is.
        if permission == Permission::Run && fresh && self.law_fault.is_none() {
            self.ref_time_s += dt;
        }
        let out = self.decide(t_s, now_ns, permission, fresh, events);
        self.note_fault();
        out
    }

    /// Takes fresh frame `f`: the velocity estimate and the frame used from now on.
    fn take_fresh(&mut self, f: &SensorFrame) {
        let q = Vec2::new(f.q[0], f.q[1]);
        let measured = f
            .has(sensor_status::HAS_VELOCITY)
            .then(|| Vec2::new(f.dq[0], f.dq[1]));
        // The time between the two samples, from their sample times (the watchdog took this
        // one only if it was sampled after the last one used). Not the sequence numbers: a
        // plant that skipped releases (a host stall) numbers its next frame one on, though
        // it was sampled several periods later, and the motion of all those periods over one
        // period reads a velocity many times too high, which the D term and the speed limit
        // then act on. Of the emulator's plants, one period between frames gives exactly
        // `period_s` (same product), so runs without a stall are unchanged bit for bit.
        let dt = match &self.last {
            Some(prev) => {
                f.header
                    .sample_time_ns
                    .saturating_sub(prev.header.sample_time_ns) as f64
                    * 1e-9
            }
            None => self.period_s,
        };
        self.estimator.step(q, measured, dt);
        self.last = Some(*f);
    }

    /// The reference now (at rest while the handle holds).
    fn reference_now(&mut self, permission: Permission) -> Option<Reference> {
        let t = self.ref_time_s;
        self.trajectory.as_mut().map(|tr| {
            let r = tr.sample(t);
            if permission == Permission::Hold {
                at_rest(r)
            } else {
                r
            }
        })
    }

    /// What this cycle commands, given the watchdog's `permission` and whether the frame was
    /// `fresh`.
    fn decide(
        &mut self,
        t_s: f64,
        now_ns: u64,
        permission: Permission,
        fresh: bool,
        events: &mut EventLog,
    ) -> CycleOutput {
        let Some(used) = self.last else {
            let reference = self.reference_now(permission);
            let x_ref = self.x_ref_of(reference.as_ref());
            return self.braking(Vec2::zeros(), x_ref, None, fresh);
        };
        let q = Vec2::new(used.q[0], used.q[1]);
        // Parked (service mode, idle) or a fault of the sensors: brake at once. A parked arm
        // is not energized for a controlled stop either: it is braked already.
        if self.parked || permission == Permission::Brake {
            let reference = self.reference_now(permission);
            let x_ref = self.x_ref_of(reference.as_ref());
            return self.braking(q, x_ref, Some(&used), fresh);
        }
        // Any other latched fault, the law's own included: the controlled stop.
        if permission == Permission::Stop || self.law_fault.is_some() {
            return self.safe_stop(t_s, q, &used, fresh, events, now_ns);
        }
        if !fresh {
            return self.repeat(self.last_out, q, &used);
        }
        let reference = self.reference_now(permission);
        let m = Measurement::decode(&used, t_s, self.estimator.estimate());
        let result = {
            let mut ctx = LawContext::new(now_ns, events);
            self.law
                .step(&m, reference.as_ref(), self.period_s, &mut ctx)
        };
        match result {
            Ok(cmd) => {
                self.last_x_ref = cmd.x_ref;
                let x = self.arm.forward(q);
                let check = LawCheck {
                    q,
                    dq: m.dq,
                    demand: cmd.demand,
                    x_ref: cmd.x_ref,
                    tracking_error_m: (cmd.x_ref - x).norm(),
                };
                if self.watchdog.after_law(permission, &check, now_ns, events) == Permission::Brake
                {
                    // A limit latched on this very command: the controlled stop starts now,
                    // on this frame, instead of the command that broke the limit.
                    return self.safe_stop(t_s, q, &used, fresh, events, now_ns);
                }
                let out = self.commanded(&cmd, &m, x, &used, fresh);
                self.last_out = Some(out);
                out
            }
            Err(e) => {
                let (fault, reason) = match e {
                    LawError::Unreachable(_) => (
                        Fault::ReferenceUnreachable,
                        "the reference left the workspace (IK failed); stopping",
                    ),
                    LawError::PathUnreachable(_) => (
                        Fault::ReferenceUnreachable,
                        "the law's own path left the workspace (IK failed); stopping",
                    ),
                    LawError::NoReference => (
                        Fault::ReferenceUnreachable,
                        "the law tracks a time reference and the scenario has none; stopping",
                    ),
                    LawError::Singular { .. } => (
                        Fault::SingularPose,
                        "a Cartesian law reached a singular pose (q2 = 0 or pi: no M_x); stopping",
                    ),
                };
                self.law_fault = Some(fault);
                events.push(Event {
                    t_ns: now_ns,
                    source: armloop_rt::EventSource::Controller,
                    kind: fault.into(),
                    reason,
                    value: t_s,
                });
                // The sensors are fine: hold where the arm is (the hold needs no IK), then
                // brake; a hold the law cannot give either brakes at once.
                self.safe_stop(t_s, q, &used, fresh, events, now_ns)
            }
        }
    }

    /// The output of a cycle without a fresh frame: `last` (the last command decided on a
    /// fresh frame) again, marked not fresh; the brake if there is none.
    fn repeat(&self, last: Option<CycleOutput>, q: Vec2, used: &SensorFrame) -> CycleOutput {
        match last {
            Some(out) => CycleOutput {
                fresh: false,
                ..out
            },
            None => self.braking(q, self.last_x_ref, Some(used), false),
        }
    }

    /// Records the first fault latched, for the report (the watchdog orders the faults
    /// latched by what they mean for the stop, not by when).
    fn note_fault(&mut self) {
        if self.first_fault.is_none() {
            self.first_fault = self.law_fault.or(self.watchdog.fault());
        }
    }

    /// The tip reference shown when no law command gives one (braking, the safe stop): the
    /// time reference's tip, or the last one a law reported. Computed only on those paths; a
    /// law's command carries its own `x_ref`.
    fn x_ref_of(&self, reference: Option<&Reference>) -> Vec2 {
        reference
            .map(|r| r.tip(&self.arm))
            .unwrap_or(self.last_x_ref)
    }

    /// The output of a law's command `cmd` on measurement `m` (tip at `x`).
    fn commanded(
        &self,
        cmd: &Command,
        m: &Measurement,
        x: Vec2,
        used: &SensorFrame,
        fresh: bool,
    ) -> CycleOutput {
        let base = CycleOutput::braking(Some(used), fresh, self.actuator.command(Vec2::zeros()))
            .measured(m.q, m.dq, x)
            .reference(cmd.q_ref, cmd.x_ref)
            .pointer(cmd.pointer);
        match cmd.demand {
            Demand::JointTorque(tau) => base.joint_torque(tau, self.actuator.command(tau)),
            Demand::MotorTorque(motor) => base.motor_torque(motor),
        }
    }

    /// After a latched fault that leaves the sensors trustworthy (the sensors' own brake
    /// before this is called): by the law's stop policy, hold where the arm was when the stop
    /// began, for `hold_before_brake_s`, then brake; or brake at once. The hold is closed-loop:
    /// the law's `hold_at` on each fresh frame (joint torques clamped to the limits); a cycle
    /// without a fresh frame repeats the last hold command (its first, with none yet, holds on
    /// the frame the stop began with, where the hold's error is zero).
    fn safe_stop(
        &mut self,
        t_s: f64,
        q: Vec2,
        used: &SensorFrame,
        fresh: bool,
        events: &mut EventLog,
        now_ns: u64,
    ) -> CycleOutput {
        let (since, q_hold) = *self.fault_hold.get_or_insert((t_s, q));
        let x_hold = self.arm.forward(q_hold);
        let brake_at_once = self.law.stop_policy() == StopPolicy::BrakeAtOnce;
        if brake_at_once || t_s - since >= self.hold_before_brake_s {
            return self.braking(q, x_hold, Some(used), fresh);
        }
        if !fresh && self.last_hold.is_some() {
            return self.repeat(self.last_hold, q, used);
        }
        let m = Measurement::decode(used, t_s, self.estimator.estimate());
        let result = {
            let mut ctx = LawContext::new(now_ns, events);
            self.law.hold_at(&m, q_hold, self.period_s, &mut ctx)
        };
        let Ok(cmd) = result else {
            return self.braking(q, x_hold, Some(used), fresh);
        };
        let held = Command {
            demand: match cmd.demand {
                Demand::JointTorque(mut tau) => {
                    if let Some(max) = self.tau_max {
                        for i in 0..2 {
                            tau[i] = tau[i].clamp(-max[i], max[i]);
                        }
                    }
                    Demand::JointTorque(tau)
                }
                motor => motor,
            },
            pointer: Vec2::zeros(),
            q_ref: q_hold,
            x_ref: x_hold,
        };
        let finite = match held.demand {
            Demand::JointTorque(tau) => tau.iter().all(|v| v.is_finite()),
            Demand::MotorTorque(motor) => motor.iter().all(|v| v.is_finite()),
        };
        if !finite {
            return self.braking(q, x_hold, Some(used), fresh);
        }
        let out = self.commanded(&held, &m, self.arm.forward(q), used, fresh);
        self.last_hold = Some(out);
        out
    }

    fn braking(
        &self,
        q: Vec2,
        x_ref: Vec2,
        used: Option<&SensorFrame>,
        fresh: bool,
    ) -> CycleOutput {
        CycleOutput::braking(used, fresh, self.actuator.command(Vec2::zeros()))
            .measured(q, self.estimator.estimate(), self.arm.forward(q))
            .reference(q, x_ref)
    }
}

/// The same reference point with zero velocity and acceleration (a hold).
fn at_rest(r: Reference) -> Reference {
    match r {
        Reference::Cartesian(mut c) => {
            c.v = Vec2::zeros();
            c.a = Vec2::zeros();
            Reference::Cartesian(c)
        }
        Reference::Joint(mut j) => {
            j.dq = Vec2::zeros();
            j.ddq = Vec2::zeros();
            Reference::Joint(j)
        }
    }
}

/// Releases of a loop of period `period_ns` covering `t_s` seconds, at least 1 (rounded up;
/// a time that is a whole number of periods up to float noise is that number).
fn releases(t_s: f64, period_ns: u64) -> u32 {
    let x = t_s * 1e9 / period_ns.max(1) as f64;
    let n = if (x - x.round()).abs() < 1e-6 {
        x.round()
    } else {
        x.ceil()
    };
    // Validated times are finite and bounded; the clamp keeps a NaN or overflow harmless.
    n.clamp(1.0, f64::from(u32::MAX)) as u32
}

/// The watchdog a scenario's `[safety]` table describes. The one place where the times of
/// `[safety]` (s) become counts of the loop's releases.
pub fn watchdog_config(s: &scenarios::SafetyConfig, period_ns: u64) -> WatchdogConfig {
    let d = &s.deadline;
    WatchdogConfig {
        sensor_stale_cycles: releases(s.sensor_stale_s(), period_ns),
        invalid_frame_limit: s.invalid_frame_limit,
        deadline: DeadlinePolicy {
            max_consecutive: releases(d.max_late_s, period_ns),
            // "More than" this many: a time of 0 s tolerates no miss at all.
            max_in_window: if d.max_late_in_window_s > 0.0 {
                releases(d.max_late_in_window_s, period_ns)
            } else {
                0
            },
            window_cycles: releases(d.window_s, period_ns),
        },
        limits: Limits {
            q_min: s.limits.q_min,
            q_max: s.limits.q_max,
            dq_max: s.limits.dq_max,
            tau_max: s.limits.tau_max,
            motor_torque_max: s.limits.motor_torque_max,
            tracking_error_max_m: s.limits.tracking_error_max_m,
        },
        handle: s.handle.map(|h| HandleLimits {
            f_u_min: h.f_u_min,
            f_u_alarm: h.f_u_alarm,
        }),
    }
}
