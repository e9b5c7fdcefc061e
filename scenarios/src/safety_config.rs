//! `[safety]`: the controller-side watchdog's limits and their defaults (why each default is
//! what it is: beside it).

use crate::checks::invalid;
use crate::error::ScenarioError;
use serde::{Deserialize, Serialize};

/// `[safety]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyConfig {
    /// Cycles without a new sensor sequence number before `sensor_stale` latches. Absent:
    /// [`DEFAULT_SENSOR_STALE_NS`] worth of cycles (at least 3), see
    /// [`SafetyConfig::sensor_stale_cycles_at`]. A plant that dies is seen at once (its
    /// process is watched); this catches one that is alive but silent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_stale_cycles: Option<u32>,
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

/// `[safety.deadline]`: N misses in a row or more than M in a window latch `deadline_fault`.
/// A cycle misses when its command is late or releases were skipped before it, so one
/// stall of a few ms (a VM's vCPU, an interrupt storm) is one or two misses at 1 kHz.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeadlineConfig {
    /// Misses in a row that latch (default 10: an isolated stall gives 1-2 at 1 kHz; 10 in a
    /// row is a loop that cannot keep up). Counted in cycles: check it for 10 kHz scenarios on
    /// a host that stalls for a millisecond or more.
    #[serde(default = "default_consecutive")]
    pub max_consecutive: u32,
    /// More misses than this within the window latch (default 100, i.e. 10 %: a late cycle
    /// delays one command by one period, which a well-damped loop rides out; a loop that misses
    /// more than one cycle in ten is not keeping its contract).
    #[serde(default = "default_in_window")]
    pub max_in_window: u32,
    /// The window, in cycles (default 1000; at most 4096).
    #[serde(default = "default_window")]
    pub window_cycles: u32,
}

impl Default for DeadlineConfig {
    fn default() -> Self {
        Self {
            max_consecutive: default_consecutive(),
            max_in_window: default_in_window(),
            window_cycles: default_window(),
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

/// How long the sensor stream may pause before `sensor_stale` latches when
/// `sensor_stale_cycles` is absent: 100 ms, the same as the plant's default command timeout
/// and for the same reason (see `scenarios::MIN_DEFAULT_COMMAND_TIMEOUT_NS`).
pub const DEFAULT_SENSOR_STALE_NS: u64 = 100_000_000;

fn default_invalid_limit() -> u32 {
    3
}
fn default_consecutive() -> u32 {
    10
}
fn default_in_window() -> u32 {
    100
}
fn default_window() -> u32 {
    1000
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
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
    /// `sensor_stale_cycles` for a loop period of `period_ns`: as given, or
    /// [`DEFAULT_SENSOR_STALE_NS`] worth of cycles (at least 3).
    pub fn sensor_stale_cycles_at(&self, period_ns: u64) -> u32 {
        self.sensor_stale_cycles.unwrap_or_else(|| {
            let cycles = DEFAULT_SENSOR_STALE_NS.div_ceil(period_ns.max(1)).max(3);
            u32::try_from(cycles).unwrap_or(u32::MAX)
        })
    }

    /// Checks every value.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        if let Some(n) = self.sensor_stale_cycles {
            if !(1..=100_000).contains(&n) {
                return Err(invalid(
                    file,
                    "safety.sensor_stale_cycles",
                    n,
                    "must be 1..=100000 cycles",
                ));
            }
        }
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
        let d = &self.deadline;
        if d.max_consecutive == 0 {
            return Err(invalid(
                file,
                "safety.deadline.max_consecutive",
                0,
                "must be >= 1",
            ));
        }
        if !(1..=4096).contains(&d.window_cycles) {
            return Err(invalid(
                file,
                "safety.deadline.window_cycles",
                d.window_cycles,
                "must be 1..=4096 cycles",
            ));
        }
        if d.max_in_window >= d.window_cycles {
            return Err(invalid(
                file,
                "safety.deadline.max_in_window",
                d.max_in_window,
                "must be below window_cycles",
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
