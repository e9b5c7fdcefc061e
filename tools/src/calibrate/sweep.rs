//! `armloop calibrate --sweep`: with the arm hanging free in its vertical plane, each joint in
//! turn is driven through a slow ladder of currents (the other joint limp, torque off) and
//! left to settle at every step; the settled poses' gravity torques from the arm model against
//! the currents give the torque constant (`fit.rs`). The scenario's `zero_offset` and
//! `direction` are used as they stand: calibrate them first.
//!
//! Safety, on a real arm as on the emulated bus: torque is on for the swept servo only and
//! only during its sweep; its Current Limit (38) is lowered to just above the ladder's top
//! current (never above the scenario's `current_limit_a`), so the servo itself caps a wrong
//! command; its Bus Watchdog is armed (the scenario's `bus_watchdog_ms`) so the servo stops by
//! itself if this process dies; every 20 ms both joints are read and the sweep stops past
//! [`MAX_SPEED_RAD_S`] (or the joint's `dq_max` if lower) or [`MAX_TRAVEL_RAD`] from the start
//! pose; on every exit (done, error, bound, Ctrl-C) each servo gets Goal Current 0 then
//! Torque Enable 0.

use super::fit::{fit, ladder, Fit, Point};
use super::servo_io::Servos;
use super::CalibrateError;
use arm_model::{Arm, Vec2};
use armloop_rt::TerminationFlag;
use scenarios::DynamixelConfig;
use std::io::Write;
use std::time::{Duration, Instant};

/// Sampling period of the sweep (both servos read, bounds checked).
const SAMPLE: Duration = Duration::from_millis(20);
/// A step's current is ramped over this long. ASSUMPTION (chosen here): slow against the
/// hanging arm's swing (about 1 s period for the shipped XM430 arm), so it rises quasi-statically.
const RAMP_S: f64 = 0.5;
/// Settled: both joints within [`SETTLE_TICKS`] over the last [`SETTLE_SAMPLES`] samples.
const SETTLE_SAMPLES: usize = 20;
const SETTLE_TICKS: i32 = 2;
/// A step that does not settle in this long stops the sweep.
const STEP_TIMEOUT: Duration = Duration::from_secs(8);
/// Waiting for the limp arm to come to rest before a joint's sweep.
const REST_TIMEOUT: Duration = Duration::from_secs(15);
/// ASSUMPTION (chosen here): the sweep's speed bound (rad/s, either joint): a quasi-static
/// sweep moves far slower; a joint faster than this is running away.
pub const MAX_SPEED_RAD_S: f64 = 1.5;
/// ASSUMPTION (chosen here): the travel bound (rad, either joint, from the pose the sweep
/// started in): the ladder's top (0.65 of the joint's largest gravity torque) lifts a joint
/// about 0.7 rad; past 1.2 rad it is going over the top.
pub const MAX_TRAVEL_RAD: f64 = 1.2;
/// The limp arm hangs free: at rest with each joint's gravity torque under this fraction of
/// its largest (not resting against a stop).
const HANGING_FRACTION: f64 = 0.35;
/// The Current Limit written for the sweep, as a multiple of the ladder's top current.
const CEILING_MARGIN: f64 = 1.25;
/// An estimate is kept only if the joint's gravity torque spanned at least this fraction of
/// its largest (the ladder asks for 0.5) and the fit's residual is under
/// [`MAX_RELATIVE_RESIDUAL`] of the mean gravity torque.
const MIN_SPAN_FRACTION: f64 = 0.2;
/// A settled point counts only if the joint moved at least this many encoder ticks into it,
/// the way the ladder went (more than the settling criterion lets a creeping joint move).
const MIN_MOVE_TICKS: f64 = 3.0;
/// And at least this many points must count.
const MIN_POINTS: usize = 4;
const MAX_RELATIVE_RESIDUAL: f64 = 0.2;

/// One joint's sweep result.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// 0-based joint.
    pub joint: usize,
    pub fit: Option<Fit>,
    /// The estimate, or why there is none.
    pub estimate: Result<f64, String>,
    /// Largest gravity torque of the joint in the sweep's configuration (N m).
    pub gravity_max_nm: f64,
}

/// The servos' angles and speeds in frame A through the scenario's mapping.
struct Mapping<'a> {
    cfg: &'a DynamixelConfig,
    rad_per_tick: f64,
    rad_s_per_unit: f64,
    unit_a: f64,
}

/// One sample of both servos.
#[derive(Debug, Clone, Copy)]
struct Sample {
    ticks: [i32; 2],
    q: [f64; 2],
    dq: [f64; 2],
    current_a: [f64; 2],
}

impl Mapping<'_> {
    fn s(&self, j: usize) -> f64 {
        f64::from(self.cfg.joints[j].direction) * self.cfg.joints[j].gear_ratio
    }

    fn sample(&self, bus: &mut Servos) -> Result<Sample, CalibrateError> {
        let mut s = Sample {
            ticks: [0; 2],
            q: [0.0; 2],
            dq: [0.0; 2],
            current_a: [0.0; 2],
        };
        for j in 0..2 {
            let (cur, vel, pos) = bus.present(self.cfg.ids[j])?;
            let jc = &self.cfg.joints[j];
            s.ticks[j] = pos;
            // q = direction × (ticks − zero_offset) × rad/tick / gear (the driver's conversion).
            s.q[j] = f64::from(jc.direction)
                * f64::from(pos.saturating_sub(jc.zero_offset))
                * self.rad_per_tick
                / jc.gear_ratio;
            s.dq[j] =
                f64::from(jc.direction) * f64::from(vel) * self.rad_s_per_unit / jc.gear_ratio;
            s.current_a[j] = f64::from(cur) * self.unit_a;
        }
        Ok(s)
    }
}

/// Goal Current 0 then Torque Enable 0 on every servo when dropped (a panic, an early
/// return) unless [`Torque::finish`] did it and reported the outcome.
struct Torque<'a> {
    bus: &'a mut Servos,
    ids: [u8; 2],
    done: bool,
}

impl Torque<'_> {
    fn stop_all(&mut self) -> Result<(), CalibrateError> {
        // Every servo is stopped even when an earlier one failed (no short-circuit).
        let mut first = Ok(());
        for id in self.ids {
            let r = self.bus.stop(id);
            if first.is_ok() {
                first = r;
            }
        }
        first
    }

    fn finish(mut self) -> Result<(), CalibrateError> {
        self.done = true;
        self.stop_all()
    }
}

impl Drop for Torque<'_> {
    fn drop(&mut self) {
        if !self.done {
            let _ = self.stop_all();
        }
    }
}

/// Runs the sweep of `joints` (0-based); prints progress on `out`. Torque is off on every
/// servo when this returns, whatever it returns (or the error says the stop failed too).
pub fn run(
    bus: &mut Servos,
    cfg: &DynamixelConfig,
    arm: &Arm,
    joints: &[usize],
    stop: &TerminationFlag,
    out: &mut dyn Write,
) -> Result<Vec<SweepResult>, CalibrateError> {
    let model = bus.model;
    let map = Mapping {
        cfg,
        rad_per_tick: model.rad_per_tick(),
        rad_s_per_unit: model.velocity_unit_rad_s,
        unit_a: model.current_unit_a,
    };
    // The largest gravity torque each joint meets with the other one hanging limp: link 2
    // hangs plumb while joint 1 is swept (G1 = g_1 cos q1), and link 2 horizontal is joint 2's
    // largest (G2 = g_2 cos(q1+q2)); SEEDS-SPEC §0.2 through `Arm::gravity`.
    let half_pi = core::f64::consts::FRAC_PI_2;
    let g_max = [
        arm.gravity(Vec2::new(0.0, -half_pi))[0].abs(),
        arm.gravity(Vec2::new(0.0, 0.0))[1].abs(),
    ];
    let mut guard = Torque {
        bus,
        ids: cfg.ids,
        done: false,
    };
    let mut results = Vec::new();
    let mut failure = None;
    for &j in joints {
        match sweep_joint(&mut guard, &map, arm, j, g_max, stop, out) {
            Ok(r) => results.push(r),
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
        if let Err(e) = guard.bus.stop(cfg.ids[j]) {
            failure = Some(e);
            break;
        }
    }
    let stopped = guard.finish();
    match (failure, stopped) {
        (Some(e), Ok(())) => Err(e),
        (Some(e), Err(s)) => Err(CalibrateError::Bus(format!(
            "{e}; and the stop failed too ({s}): switch the servos' power off"
        ))),
        (None, Err(s)) => Err(s),
        (None, Ok(())) => Ok(results),
    }
}

fn gravity(arm: &Arm, q: [f64; 2]) -> [f64; 2] {
    let g = arm.gravity(Vec2::new(q[0], q[1]));
    [g[0], g[1]]
}

/// Sleeps to `next` and moves it one sample on.
fn pace(next: &mut Instant) {
    *next += SAMPLE;
    let now = Instant::now();
    if *next > now {
        std::thread::sleep(*next - now);
    } else {
        *next = now;
    }
}

fn interrupted(stop: &TerminationFlag) -> Result<(), CalibrateError> {
    if stop.is_raised() {
        Err(CalibrateError::Stopped(
            "interrupted (SIGINT/SIGTERM)".to_string(),
        ))
    } else {
        Ok(())
    }
}

/// Checks the bounds on sample `s` against the start pose `q0`.
fn bounds(
    s: &Sample,
    q0: [f64; 2],
    speed_max: [f64; 2],
    stop: &TerminationFlag,
) -> Result<(), CalibrateError> {
    interrupted(stop)?;
    for j in 0..2 {
        if s.dq[j].abs() > speed_max[j] {
            return Err(CalibrateError::Stopped(format!(
                "joint {} moved at {:.2} rad/s, past the sweep's speed bound {:.2} rad/s",
                j + 1,
                s.dq[j],
                speed_max[j]
            )));
        }
        if (s.q[j] - q0[j]).abs() > MAX_TRAVEL_RAD {
            return Err(CalibrateError::Stopped(format!(
                "joint {} travelled {:.2} rad from where the sweep started, past the bound {MAX_TRAVEL_RAD} rad (going over the top: is torque_constant_nm_per_a far too low, or direction wrong?)",
                j + 1,
                s.q[j] - q0[j]
            )));
        }
    }
    Ok(())
}

/// Samples until both joints are settled (the last [`SETTLE_SAMPLES`] within
/// [`SETTLE_TICKS`]) or `timeout`; returns the window.
fn settle(
    bus: &mut Servos,
    map: &Mapping,
    next: &mut Instant,
    timeout: Duration,
    mut check: impl FnMut(&Sample) -> Result<(), CalibrateError>,
) -> Result<Option<Vec<Sample>>, CalibrateError> {
    let until = Instant::now() + timeout;
    let mut window: Vec<Sample> = Vec::with_capacity(SETTLE_SAMPLES + 1);
    while Instant::now() < until {
        let s = map.sample(bus)?;
        check(&s)?;
        window.push(s);
        if window.len() > SETTLE_SAMPLES {
            window.remove(0);
        }
        if window.len() == SETTLE_SAMPLES
            && (0..2).all(|j| {
                let (lo, hi) = window.iter().fold((i32::MAX, i32::MIN), |(lo, hi), s| {
                    (lo.min(s.ticks[j]), hi.max(s.ticks[j]))
                });
                hi.saturating_sub(lo) <= SETTLE_TICKS
            })
        {
            return Ok(Some(window));
        }
        pace(next);
    }
    Ok(None)
}

fn mean_q(window: &[Sample]) -> [f64; 2] {
    let n = window.len().max(1) as f64;
    [0, 1].map(|j| window.iter().map(|s| s.q[j]).sum::<f64>() / n)
}

fn sweep_joint(
    guard: &mut Torque,
    map: &Mapping,
    arm: &Arm,
    j: usize,
    g_max: [f64; 2],
    stop: &TerminationFlag,
    out: &mut dyn Write,
) -> Result<SweepResult, CalibrateError> {
    let cfg = map.cfg;
    let id = cfg.ids[j];
    let jc = &cfg.joints[j];
    let bus = &mut *guard.bus;
    let model = bus.model;
    let s = map.s(j);
    let speed_max = [0, 1].map(|k| MAX_SPEED_RAD_S.min(cfg.joints[k].dq_max));
    let mut next = Instant::now();
    // 1. The limp arm at rest, hanging free.
    let rest =
        settle(bus, map, &mut next, REST_TIMEOUT, |_| interrupted(stop))?.ok_or_else(|| {
            CalibrateError::Measurement(format!(
            "joint {}: the limp arm did not come to rest within {} s: steady it, then run again",
            j + 1,
            REST_TIMEOUT.as_secs()
        ))
        })?;
    let q0 = mean_q(&rest);
    let g0 = gravity(arm, q0);
    for k in 0..2 {
        if g0[k].abs() > HANGING_FRACTION * g_max[k] {
            return Err(CalibrateError::Measurement(format!(
                "the arm is not hanging free: at rest at q = ({:.3}, {:.3}) rad joint {} carries {:.3} N m of gravity torque (of {:.3} N m at most): resting on a stop or held? With gravity along -y it hangs at q = (-1.571, 0): let it hang, then run again (check zero_offset and direction first)",
                q0[0], q0[1], k + 1, g0[k], g_max[k]
            )));
        }
    }
    // 2. The ladder in servo current, from the scenario's torque constant (only its scale:
    // the fit finds the true one).
    let unit = model.current_unit_a;
    let raw_of = |fraction: f64| -> i16 {
        let amps = fraction * g_max[j] / (s * jc.torque_constant_nm_per_a);
        let raw = (amps / unit).round();
        let raw = if raw == 0.0 { amps.signum() } else { raw };
        raw.clamp(-32767.0, 32767.0) as i16
    };
    let steps = ladder();
    let top_raw = steps
        .iter()
        .map(|&(f, _, _)| raw_of(f).unsigned_abs())
        .max()
        .unwrap_or(1);
    let limit_raw = (jc.current_limit_a / unit).floor();
    let ceiling_raw = (f64::from(top_raw) * CEILING_MARGIN).ceil().min(limit_raw);
    if ceiling_raw < f64::from(top_raw) {
        return Err(CalibrateError::Measurement(format!(
            "joint {}: the sweep's top current {:.3} A is above current_limit_a = {} A",
            j + 1,
            f64::from(top_raw) * unit,
            jc.current_limit_a
        )));
    }
    let ceiling = ceiling_raw as u16;
    let _ = writeln!(
        out,
        "joint {} (servo {id}): sweeping up to {:.3} A (Current Limit {:.3} A for the sweep), {} steps; joint {} limp. Keep clear of the arm.",
        j + 1,
        f64::from(top_raw) * unit,
        f64::from(ceiling) * unit,
        steps.len(),
        2 - j
    );
    // 3. Torque on, current mode, low ceiling, watchdog armed (all EEPROM writes first, with
    // torque off; Goal Current 0 after the mode change, which resets it to the limit).
    let a = &model.addr;
    bus.torque_off(id)?;
    bus.write(
        id,
        a.operating_mode,
        &[hw_driver::dynamixel::model::OPERATING_MODE_CURRENT],
        "Operating Mode = current",
    )?;
    bus.write(id, a.current_limit, &ceiling.to_le_bytes(), "Current Limit")?;
    bus.goal_current(id, 0)?;
    bus.write(id, a.bus_watchdog, &[0], "Bus Watchdog = 0 (clear)")?;
    let wd = u8::try_from(cfg.bus_watchdog_ms / 20)
        .unwrap_or(127)
        .clamp(1, 127);
    bus.write(id, a.bus_watchdog, &[wd], "Bus Watchdog")?;
    bus.write(id, a.torque_enable, &[1], "Torque Enable = 1")?;
    let check = |smp: &Sample| bounds(smp, q0, speed_max, stop);
    let mut points = Vec::new();
    let mut raw_now: i16 = 0;
    let mut q_prev = q0;
    let ramp_samples = (RAMP_S / SAMPLE.as_secs_f64()).ceil() as i32;
    for &(fraction, _, rising) in &steps {
        let target = raw_of(fraction);
        for n in 1..=ramp_samples {
            let r = f64::from(raw_now)
                + f64::from(target - raw_now) * f64::from(n) / f64::from(ramp_samples);
            bus.goal_current(id, r.round() as i16)?;
            let smp = map.sample(bus)?;
            check(&smp)?;
            pace(&mut next);
        }
        raw_now = target;
        let window = settle(bus, map, &mut next, STEP_TIMEOUT, check)?.ok_or_else(|| {
            CalibrateError::Measurement(format!(
                "joint {}: did not settle within {} s at {:.3} A: the arm keeps moving (swinging, or held by hand?)",
                j + 1,
                STEP_TIMEOUT.as_secs(),
                f64::from(target) * unit
            ))
        })?;
        let q = mean_q(&window);
        let current_a = window.iter().map(|w| w.current_a[j]).sum::<f64>() / window.len() as f64;
        let g = gravity(arm, q)[j];
        // Only a point the joint moved into, the way the ladder went, lies on its friction
        // line (fit.rs); one it stayed at (inside the band, or still creeping the old way
        // just after the ladder turned) is left out.
        let moved = (q[j] - q_prev[j]) * if rising { 1.0 } else { -1.0 };
        let kept = moved >= MIN_MOVE_TICKS * map.rad_per_tick / jc.gear_ratio;
        let _ = writeln!(
            out,
            "  {} {:.3} A: settled at q = ({:+.3}, {:+.3}) rad, gravity torque {:+.4} N m{}",
            if rising { "up  " } else { "down" },
            current_a,
            q[0],
            q[1],
            g,
            if kept {
                ""
            } else {
                " (inside the friction band: not used)"
            }
        );
        if kept {
            points.push(Point {
                current_a,
                gravity_nm: g,
                rising,
            });
        }
        q_prev = q;
    }
    // 4. Down to zero as slowly, then torque off (the caller).
    for n in 1..=(2 * ramp_samples) {
        let r = f64::from(raw_now) * (1.0 - f64::from(n) / f64::from(2 * ramp_samples));
        bus.goal_current(id, r.round() as i16)?;
        let smp = map.sample(bus)?;
        check(&smp)?;
        pace(&mut next);
    }
    bus.stop(id)?;
    bus.write(id, a.bus_watchdog, &[0], "Bus Watchdog = 0 (off)")?;
    let f = fit(&points, s);
    let estimate = judge(j, f, g_max[j], &points);
    Ok(SweepResult {
        joint: j,
        fit: f,
        estimate,
        gravity_max_nm: g_max[j],
    })
}

/// The estimate of joint `j`, or why the points do not give one.
fn judge(j: usize, f: Option<Fit>, g_max: f64, points: &[Point]) -> Result<f64, String> {
    let n = points.len();
    let f = match f {
        Some(f) if n >= MIN_POINTS => f,
        _ => {
            return Err(format!(
                "only {n} of the ladder's points moved joint {} (at least {MIN_POINTS} needed): its friction holds it against its own gravity torque",
                j + 1
            ))
        }
    };
    let asked = (super::fit::TOP - super::fit::STEPS[0]) * g_max;
    if f.span_nm < MIN_SPAN_FRACTION * g_max {
        return Err(format!(
            "the gravity torque of joint {} spanned only {:.4} N m of the {asked:.4} N m the ladder asked for ({n} points, friction about {:.3} N m): its friction is too large against its own gravity torque for an estimate",
            j + 1,
            f.span_nm,
            f.friction_nm
        ));
    }
    let mean_g = points.iter().map(|p| p.gravity_nm.abs()).sum::<f64>() / n as f64;
    let positive = f.k_nm_per_a > 0.0;
    if f.residual_nm > MAX_RELATIVE_RESIDUAL * mean_g || !positive {
        return Err(format!(
            "the points of joint {} do not fit G = k_t I -/+ c (k_t {:.3} N m/A, c {:.3} N m, residual {:.4} N m against a mean gravity torque of {:.4} N m)",
            j + 1,
            f.k_nm_per_a,
            f.friction_nm,
            f.residual_nm,
            mean_g
        ));
    }
    Ok(f.k_nm_per_a)
}

/// Today's date (UTC) as YYYY-MM-DD, for the ESTIMATED mark.
pub fn today_utc() -> String {
    let days = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() / 86_400)
        .unwrap_or(0) as i64;
    let (y, m, d) = armloop_rt::civil_from_days(days);
    format!("{y:04}-{m:02}-{d:02}")
}
