//! `[safety]`: the controller-side watchdog's limits and their defaults (why each default is
//! what it is: beside it).

use crate::checks::invalid;
use crate::error::ScenarioError;
use crate::schema::DEFAULT_COMMAND_TIMEOUT_S;
use serde::{Deserialize, Serialize};

/// A key that was renamed: any value is read so that validation can name its replacement
/// (one clear error instead of serde's list of every known key).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RetiredKey;

impl<'de> Deserialize<'de> for RetiredKey {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        serde::de::IgnoredAny::deserialize(d).map(|_| RetiredKey)
    }
}

/// `[safety]`. Every limit on time is written in seconds: a count of cycles means a different
/// time at every rate. The controller converts to cycles in one place
/// (`controller::cycle::watchdog_config`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyConfig {
    /// How long no new sensor sequence number may arrive before `sensor_stale` latches (s).
    /// Absent: [`DEFAULT_SENSOR_STALE_S`]. A plant that dies is seen at once (its process is
    /// watched); this catches one that is alive but silent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_stale_s: Option<f64>,
    /// Retired (cycles): replaced by `sensor_stale_s`.
    #[serde(default, skip_serializing)]
    pub sensor_stale_cycles: Option<RetiredKey>,
    /// Invalid sensor frames in a row before `invalid_frame` latches.
    #[serde(default = "default_invalid_limit")]
    pub invalid_frame_limit: u32,
    /// Deadline compliance.
    #[serde(default)]
    pub deadline: DeadlineConfig,
    /// Joint, torque and tracking limits.
    #[serde(default)]
    pub limits: LimitsConfig,
    /// The dead-man's handle; absent for rigs without one.
    #[serde(default)]
    pub handle: Option<HandleConfig>,
    /// A latched fault that leaves the sensors trustworthy (limits, deadlines, an operator
    /// stop) first holds the arm where it was for this long, then brakes (s). Faults of the
    /// sensor channel brake at once. Default 0.1 s (ASSUMPTION: a controlled stop, as drives do).
    #[serde(default = "default_hold_before_brake")]
    pub hold_before_brake_s: f64,
}

fn default_hold_before_brake() -> f64 {
    0.1
}

/// `[safety.deadline]`, in time: a release misses when its command is late or it was skipped
/// (it had passed while an earlier cycle ran), so a stall of D seconds misses D seconds of
/// releases at any rate. Misses covering `max_late_s` in a row, or more than
/// `max_late_in_window_s` of misses within the last `window_s`, latch `deadline_fault`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeadlineConfig {
    /// Missed releases in a row covering this long latch (s). Default
    /// [`DEFAULT_MAX_LATE_S`]: as long as the plant's default command timeout, the silence the
    /// arm's stopping distance allows (see [`DEFAULT_COMMAND_TIMEOUT_S`]); a loop late for
    /// longer has lost its contract whether or not a command got through.
    #[serde(default = "default_max_late")]
    pub max_late_s: f64,
    /// More missed time than this within the window latches (s). Default 0.25 s in 1 s: a
    /// late release delays one command by one period, so at this bound the mean extra loop
    /// delay is a quarter period, a phase loss of ω_c·T/4 at the crossover ω_c (under 1° for
    /// any ω_c below 70 rad/s at 1 kHz), which a loop with any margin rides out. What threatens
    /// the arm is lateness without a break, which `max_late_s` bounds by the stopping
    /// distance; the window catches a loop that has lost its real-time footing (a quarter of
    /// its releases late). ASSUMPTION: no paper gives a deadline policy.
    #[serde(default = "default_late_in_window")]
    pub max_late_in_window_s: f64,
    /// The sliding window (s). Default 1 s; at most [`MAX_DEADLINE_WINDOW_RELEASES`] periods.
    #[serde(default = "default_window")]
    pub window_s: f64,
    /// Retired (cycles): replaced by `max_late_s`.
    #[serde(default, skip_serializing)]
    pub max_consecutive: Option<RetiredKey>,
    /// Retired (cycles): replaced by `max_late_in_window_s`.
    #[serde(default, skip_serializing)]
    pub max_in_window: Option<RetiredKey>,
    /// Retired (cycles): replaced by `window_s`.
    #[serde(default, skip_serializing)]
    pub window_cycles: Option<RetiredKey>,
}

impl Default for DeadlineConfig {
    fn default() -> Self {
        Self {
            max_late_s: default_max_late(),
            max_late_in_window_s: default_late_in_window(),
            window_s: default_window(),
            max_consecutive: None,
            max_in_window: None,
            window_cycles: None,
        }
    }
}

/// `[safety.limits]`: absent entries are not checked.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsConfig {
    /// Lowest joint angles (rad).
    pub q_min: Option<[f64; 2]>,
    /// Highest joint angles (rad).
    pub q_max: Option<[f64; 2]>,
    /// Largest |q'| (rad/s).
    pub dq_max: Option<[f64; 2]>,
    /// Largest |tau| commanded (N m).
    pub tau_max: Option<[f64; 2]>,
    /// Largest |torque| commanded to any worm motor of a worm-driven rig (N m at the worm).
    /// Required by a law that commands motor torques (000's guided law): `tau_max` is a joint
    /// torque and does not bound them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_torque_max: Option<f64>,
    /// Largest tip tracking error (m).
    pub tracking_error_max_m: Option<f64>,
}

/// `[safety.handle]`: no motion while the dead-man switch is open or |F_u| < f_u_min; an alarm
/// and no guided motion while |F_u| > f_u_alarm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandleConfig {
    /// F_u,min (N) of 000 eq. (2).
    pub f_u_min: f64,
    /// The maximum allowable force (N).
    pub f_u_alarm: f64,
}

/// The default sensor stale limit (s): the same as the plant's default command timeout, for
/// the same reason (the stopping distance it allows; see [`DEFAULT_COMMAND_TIMEOUT_S`]).
pub const DEFAULT_SENSOR_STALE_S: f64 = DEFAULT_COMMAND_TIMEOUT_S;

/// The default of `max_late_s` (s): the default command timeout.
pub const DEFAULT_MAX_LATE_S: f64 = DEFAULT_COMMAND_TIMEOUT_S;

/// The longest deadline window in releases, so that the controller's history of misses is a
/// fixed array.
pub const MAX_DEADLINE_WINDOW_RELEASES: u64 = 65_536;

/// The largest stale limit, command timeout or `max_late_s` a scenario may set (s): beyond it
/// a silent or late loop is not being watched.
pub const MAX_WATCH_TIME_S: f64 = 10.0;

fn default_invalid_limit() -> u32 {
    3
}
fn default_max_late() -> f64 {
    DEFAULT_MAX_LATE_S
}
fn default_late_in_window() -> f64 {
    0.25
}
fn default_window() -> f64 {
    1.0
}

/// `v` (s) must be finite and within `lo..=hi` s; the message names the field, the unit and,
/// where the bound comes from the period, the period.
pub fn check_time(
    file: &str,
    field: &str,
    v: f64,
    lo: f64,
    hi: f64,
    why_lo: &str,
) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= lo - 1e-12 && v <= hi {
        Ok(())
    } else {
        Err(invalid(
            file,
            field,
            v,
            &format!("must be a time in seconds from {lo} s ({why_lo}) to {hi} s"),
        ))
    }
}

/// The error for a renamed key, naming its replacement.
pub fn retired(file: &str, old: &str, new: &str) -> ScenarioError {
    invalid(
        file,
        old,
        "set",
        &format!("was renamed: write `{new}` in seconds (a count of cycles is a different time at every rate)"),
    )
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            sensor_stale_s: None,
            sensor_stale_cycles: None,
            invalid_frame_limit: default_invalid_limit(),
            deadline: DeadlineConfig::default(),
            limits: LimitsConfig::default(),
            handle: None,
            hold_before_brake_s: default_hold_before_brake(),
        }
    }
}

fn pair_ok(v: Option<[f64; 2]>, positive: bool) -> bool {
    v.is_none_or(|p| p.iter().all(|x| x.is_finite() && (!positive || *x > 0.0)))
}

impl SafetyConfig {
    /// The sensor stale limit (s): as given or [`DEFAULT_SENSOR_STALE_S`].
    pub fn sensor_stale_s(&self) -> f64 {
        self.sensor_stale_s.unwrap_or(DEFAULT_SENSOR_STALE_S)
    }

    /// Checks every value; the time limits against the loop period `period_s`.
    pub fn validate(&self, file: &str, period_s: f64) -> Result<(), ScenarioError> {
        let d = &self.deadline;
        for (set, old, new) in [
            (
                self.sensor_stale_cycles.is_some(),
                "safety.sensor_stale_cycles",
                "safety.sensor_stale_s",
            ),
            (
                d.max_consecutive.is_some(),
                "safety.deadline.max_consecutive",
                "safety.deadline.max_late_s",
            ),
            (
                d.max_in_window.is_some(),
                "safety.deadline.max_in_window",
                "safety.deadline.max_late_in_window_s",
            ),
            (
                d.window_cycles.is_some(),
                "safety.deadline.window_cycles",
                "safety.deadline.window_s",
            ),
        ] {
            if set {
                return Err(retired(file, old, new));
            }
        }
        // Three periods: one late frame, or two, is jitter, not silence.
        check_time(
            file,
            "safety.sensor_stale_s",
            self.sensor_stale_s(),
            3.0 * period_s,
            MAX_WATCH_TIME_S,
            "3 periods",
        )?;
        if !(1..=100_000).contains(&self.invalid_frame_limit) {
            return Err(invalid(
                file,
                "safety.invalid_frame_limit",
                self.invalid_frame_limit,
                "must be 1..=100000 frames",
            ));
        }
        if !(self.hold_before_brake_s.is_finite()
            && (0.0..=5.0).contains(&self.hold_before_brake_s))
        {
            return Err(invalid(
                file,
                "safety.hold_before_brake_s",
                self.hold_before_brake_s,
                "must be 0..=5 s",
            ));
        }
        check_time(
            file,
            "safety.deadline.max_late_s",
            d.max_late_s,
            period_s,
            60.0,
            "one period",
        )?;
        check_time(
            file,
            "safety.deadline.window_s",
            d.window_s,
            period_s,
            MAX_DEADLINE_WINDOW_RELEASES as f64 * period_s,
            "one period; at most 65536 periods",
        )?;
        if !(d.max_late_in_window_s.is_finite()
            && d.max_late_in_window_s >= 0.0
            && d.max_late_in_window_s < d.window_s)
        {
            return Err(invalid(
                file,
                "safety.deadline.max_late_in_window_s",
                d.max_late_in_window_s,
                &format!(
                    "must be a time in seconds >= 0 and below window_s = {} s",
                    d.window_s
                ),
            ));
        }
        let l = &self.limits;
        for (field, v, positive) in [
            ("safety.limits.q_min", l.q_min, false),
            ("safety.limits.q_max", l.q_max, false),
            ("safety.limits.dq_max", l.dq_max, true),
            ("safety.limits.tau_max", l.tau_max, true),
        ] {
            if !pair_ok(v, positive) {
                return Err(invalid(
                    file,
                    field,
                    format!("{v:?}"),
                    if positive {
                        "must be two finite numbers > 0"
                    } else {
                        "must be two finite numbers"
                    },
                ));
            }
        }
        if let (Some(lo), Some(hi)) = (l.q_min, l.q_max) {
            if lo[0] >= hi[0] || lo[1] >= hi[1] {
                return Err(invalid(
                    file,
                    "safety.limits.q_min/q_max",
                    format!("{lo:?} / {hi:?}"),
                    "q_min must be below q_max for each joint",
                ));
            }
        }
        if let Some(m) = l.motor_torque_max {
            if !(m.is_finite() && m > 0.0) {
                return Err(invalid(
                    file,
                    "safety.limits.motor_torque_max",
                    m,
                    "must be a finite number > 0 N m (at the worm)",
                ));
            }
        }
        if let Some(e) = l.tracking_error_max_m {
            if !(e.is_finite() && e > 0.0) {
                return Err(invalid(
                    file,
                    "safety.limits.tracking_error_max_m",
                    e,
                    "must be a finite number > 0 m",
                ));
            }
        }
        if let Some(h) = &self.handle {
            if !(h.f_u_min.is_finite() && h.f_u_min >= 0.0) {
                return Err(invalid(
                    file,
                    "safety.handle.f_u_min",
                    h.f_u_min,
                    "must be a finite number >= 0 N",
                ));
            }
            if !(h.f_u_alarm.is_finite() && h.f_u_alarm > h.f_u_min) {
                return Err(invalid(
                    file,
                    "safety.handle.f_u_alarm",
                    h.f_u_alarm,
                    "must be a finite number above f_u_min (N)",
                ));
            }
        }
        Ok(())
    }
}
