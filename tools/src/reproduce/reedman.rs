//! Paper 000 (Reedman & Bouazza-Marouf) on the emulated dual-worm rig: the guided circle with
//! the operator following the pointer (Figs. 9-12), the same with compliance off, an operator
//! pushing along the tangent, the static compliance test, the 50 N self-locking test, the
//! direction-reversal test on the dual-worm joints and on the single-worm baseline, and a
//! push beyond the maximum allowable force. Offline by default (the lockstep of
//! `reedman_run`, with plant truth); `--hil` also runs the pointer circle through the daemons.

use super::reedman_plots;
use super::reedman_reversal::{self, ReversalResult};
use super::reedman_run::{self, RunResult};
use super::reedman_static::{self, StaticResult, UnpoweredResult};
use crate::error::ToolError;
use arm_model::{Arm, Vec2};
use controller::laws::p000_guided::{GuidedCircle, ReedmanConfig};
use plant_emulator::dual_worm::DriveKind;
use scenarios::{PushRule, Scenario, TrajectoryConfig};
use serde::Serialize;
use std::path::Path;

/// Where on the path a joint reversal's window starts before and ends after s* (m of arc).
pub const REVERSAL_WINDOW_M: (f64, f64) = (0.002, 0.004);

/// The paper's figures (SEEDS-SPEC §1.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperFigures {
    pub max_error_m: f64,
    pub max_x_error_m: f64,
    pub max_y_error_m: f64,
    pub static_deflection_y_mm_per_10n: f64,
    pub static_deflection_x_mm_per_10n: f64,
}

/// 000 Sec. 7 and Fig. 11.
pub const PAPER: PaperFigures = PaperFigures {
    max_error_m: 0.0016,
    max_x_error_m: 0.0006,
    max_y_error_m: 0.0015,
    static_deflection_y_mm_per_10n: 1.15,
    static_deflection_x_mm_per_10n: 0.1,
};

/// Tracking of one guided run (true tip against P(s), the desired point).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tracking {
    /// Peak |P(s) - tip| (m).
    pub max_error_m: f64,
    /// Peak |e_x| (m).
    pub max_x_error_m: f64,
    /// Peak |e_y| (m).
    pub max_y_error_m: f64,
    /// RMS |e| over the run (m).
    pub rms_error_m: f64,
    /// Peak error of the tip the encoders report (the servo's own error, m).
    pub max_encoder_error_m: f64,
    /// Time at which the desired point completed the lap (s); None if it did not.
    pub lap_time_s: Option<f64>,
    /// Share of the lap the desired point completed within the run's fixed time.
    pub progress_fraction: f64,
    /// Share of the lap the true tip covered (angle about the centre).
    pub tip_progress_fraction: f64,
    /// Peak |e| within the joint-reversal windows (m).
    pub reversal_error_m: f64,
    /// Run length (s).
    pub duration_s: f64,
    /// Plant truth: periods with a joint moving against the sign of its link torque.
    pub motion_against_user_samples: u64,
    /// Plant truth: periods with a joint moving while released or |F_u| < F_u,min.
    pub motion_without_user_samples: u64,
    /// Controller events by kind.
    pub events: std::collections::BTreeMap<String, u64>,
    /// A fault that latched, if any.
    pub fault: Option<String>,
}

/// One alarm test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AlarmResult {
    /// Peak push (N).
    pub peak_force_n: f64,
    /// `force_over_max` events raised.
    pub force_over_max_events: u64,
    pub tracking: Tracking,
}

/// Everything `reproduction.json` says about paper 000.
#[derive(Debug, Clone, Serialize)]
pub struct ReedmanResult {
    pub max_error_m: f64,
    pub max_x_error_m: f64,
    pub max_y_error_m: f64,
    pub rms_error_m: f64,
    pub lap_time_s: Option<f64>,
    pub static_deflection_x_mm_per_10n: f64,
    pub static_deflection_y_mm_per_10n: f64,
    pub reversal_error_single_worm_m: f64,
    pub reversal_error_unwinding_m: f64,
    /// Summed over every run (plant truth).
    pub motion_against_user_samples: u64,
    pub motion_without_user_samples: u64,
    pub pointer_push: Tracking,
    pub tangent_push: Tracking,
    pub pointer_push_rigid: Tracking,
    pub single_worm_rigid: Tracking,
    pub alarm: AlarmResult,
    pub static_test: StaticResult,
    /// The one-joint direction-reversal test (the source of the two reversal_error figures).
    pub reversal_dual_worm: ReversalResult,
    pub reversal_single_worm: ReversalResult,
    pub unpowered_dual_worm: UnpoweredResult,
    pub unpowered_single_worm: UnpoweredResult,
    /// Share of the circle on which a push along the tangent lies outside the cone eq. (1)
    /// accepts (000 Fig. 2 discussion).
    pub tangent_outside_cone_fraction: f64,
    /// The pointer circle over several noise seeds.
    pub seed_sweep: SeedSweep,
    /// Through the daemons (`--hil`): the pointer run's encoder-side tracking from telemetry.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hil_pointer: Option<HilResult>,
    pub paper: PaperFigures,
}

/// The pointer circle repeated with other sensor-noise seeds (the runs are deterministic per
/// seed; this shows how much the figures depend on the noise).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedSweep {
    pub seeds: Vec<u64>,
    /// Peak |e| per seed, compliance on (m).
    pub max_error_m: Vec<f64>,
    /// Peak |e| per seed, compliance off (m).
    pub max_error_rigid_m: Vec<f64>,
    /// Lap time per seed, compliance on (s).
    pub lap_time_s: Vec<Option<f64>>,
    /// Plant truth summed over the sweep's runs.
    pub motion_against_user_samples: u64,
    pub motion_without_user_samples: u64,
}

/// Sensor-noise seeds of the sweep (seed 1 is the shipped scenario's).
pub const SWEEP_SEEDS: [u64; 3] = [1, 2, 3];

/// The pointer run through the real daemons.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HilResult {
    /// Peak error of the tip the encoders report (m).
    pub max_encoder_error_m: f64,
    /// Share of the lap completed.
    pub progress_fraction: f64,
    /// Plant truth from the plant report.
    pub motion_against_user_samples: Option<u64>,
    pub motion_without_user_samples: Option<u64>,
}

fn circle_of(s: &Scenario) -> Result<(GuidedCircle, Arm), ToolError> {
    let Some(TrajectoryConfig::GuidedCircle(c)) = &s.trajectory else {
        return Err(ToolError::RunFailed(format!(
            "{}: not a guided_circle scenario",
            s.name
        )));
    };
    let arm = Arm::new(&s.arm);
    let (law, _) = ReedmanConfig::from_scenario(s, &format!("scenario {}", s.name))?;
    let circle = GuidedCircle::new(c, &arm, law.elbow)
        .map_err(|e| ToolError::RunFailed(format!("{}: {e}", s.name)))?;
    Ok((circle, arm))
}

/// The desired point's path parameter along the run, unwrapped (m, from the path's start).
fn progress(
    samples: &[reedman_run::Sample],
    circle: &GuidedCircle,
    of: impl Fn(&reedman_run::Sample) -> Vec2,
) -> Vec<f64> {
    let lap = circle.lap_length();
    let mut out = Vec::with_capacity(samples.len());
    let mut last: Option<f64> = None;
    for x in samples {
        let s = circle.nearest(of(x));
        let v = match last {
            None => s,
            Some(prev) => {
                let base = prev - prev.rem_euclid(lap);
                // The candidate nearest the previous value.
                [base + s - lap, base + s, base + s + lap].into_iter().fold(
                    f64::INFINITY,
                    |best, c| {
                        if (c - prev).abs() < (best - prev).abs() {
                            c
                        } else {
                            best
                        }
                    },
                )
            }
        };
        out.push(v);
        last = Some(v);
    }
    out
}

/// The tracking figures of one run.
pub fn tracking(r: &RunResult, s: &Scenario) -> Result<Tracking, ToolError> {
    let (circle, _) = circle_of(s)?;
    let lap = circle.lap_length();
    let laps = ReedmanConfig::from_scenario(s, &format!("scenario {}", s.name))?
        .0
        .laps;
    let refs = progress(&r.samples, &circle, |x| x.x_ref);
    let tips = progress(&r.samples, &circle, |x| x.tip);
    let s0 = refs.first().copied().unwrap_or(0.0);
    let reversals: Vec<f64> = circle.reversals().map(|(sr, _)| sr).collect();
    let in_window = |sv: f64| {
        reversals.iter().any(|&r0| {
            (-1..=(laps.ceil() as i64 + 1)).any(|k| {
                let r = r0 + k as f64 * lap;
                sv >= r - REVERSAL_WINDOW_M.0 && sv <= r + REVERSAL_WINDOW_M.1
            })
        })
    };
    let mut t = Tracking {
        max_error_m: 0.0,
        max_x_error_m: 0.0,
        max_y_error_m: 0.0,
        rms_error_m: 0.0,
        max_encoder_error_m: 0.0,
        lap_time_s: None,
        progress_fraction: 0.0,
        tip_progress_fraction: 0.0,
        reversal_error_m: 0.0,
        duration_s: r.samples.last().map(|x| x.t).unwrap_or(0.0),
        motion_against_user_samples: r.truth.motion_against_user,
        motion_without_user_samples: r.truth.motion_without_user,
        events: Default::default(),
        fault: r.fault.clone(),
    };
    let mut sum2 = 0.0;
    for (k, x) in r.samples.iter().enumerate() {
        let e = x.x_ref - x.tip;
        let n = e.norm();
        t.max_error_m = t.max_error_m.max(n);
        t.max_x_error_m = t.max_x_error_m.max(e[0].abs());
        t.max_y_error_m = t.max_y_error_m.max(e[1].abs());
        t.max_encoder_error_m = t.max_encoder_error_m.max((x.x_ref - x.tip_encoders).norm());
        sum2 += n * n;
        let done = (refs[k] - s0) / lap;
        t.progress_fraction = t.progress_fraction.max(done.min(1.0));
        t.tip_progress_fraction = t.tip_progress_fraction.max(((tips[k] - s0) / lap).min(1.0));
        if t.lap_time_s.is_none() && done >= 1.0 - 1e-6 {
            t.lap_time_s = Some(x.t);
        }
        if in_window(refs[k]) {
            t.reversal_error_m = t.reversal_error_m.max(n);
        }
    }
    if !r.samples.is_empty() {
        t.rms_error_m = (sum2 / r.samples.len() as f64).sqrt();
    }
    for e in &r.events {
        *t.events.entry(e.kind.clone()).or_insert(0) += 1;
    }
    Ok(t)
}

/// The share of the circle where a push along the tangent breaks eq. (1) for some joint.
fn tangent_outside_cone(s: &Scenario) -> Result<f64, ToolError> {
    let (circle, arm) = circle_of(s)?;
    let n = 3600;
    let mut outside = 0;
    for k in 0..n {
        let sv = circle.lap_length() * k as f64 / n as f64;
        let pj = circle
            .joint(sv)
            .map_err(|e| ToolError::RunFailed(format!("{}: {e}", s.name)))?;
        let tau = arm.jacobian(pj.q).transpose() * circle.tangent(sv);
        if (0..2).any(|j| tau[j] * pj.dq_ds[j] <= 0.0) {
            outside += 1;
        }
    }
    Ok(outside as f64 / n as f64)
}

fn run_one(s: &Scenario, dir: &Path, plots: bool) -> Result<(RunResult, Tracking), ToolError> {
    std::fs::create_dir_all(dir).map_err(|e| ToolError::File {
        file: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    crate::run_dir::write(dir, "scenario.toml", &s.to_toml_string()?)?;
    let r = reedman_run::run(s)?;
    let t = tracking(&r, s)?;
    reedman_plots::write_csv(&dir.join("truth.csv"), &r)?;
    if plots {
        reedman_plots::figures(dir, s, &r)?;
    }
    Ok((r, t))
}

fn rigid(mut s: Scenario) -> Scenario {
    if let Some(p) = s.plant.dual_worm.as_mut() {
        p.link_compliance = false;
    }
    s.name = format!("{}-rigid", s.name);
    s
}

/// Runs paper 000's experiments into `out/reedman/`.
pub fn reproduce(out: &Path, hil: bool) -> Result<ReedmanResult, ToolError> {
    let dir = out.join("reedman");
    let pointer = Scenario::builtin("reedman-pointer")?;
    let tangent = Scenario::builtin("reedman-tangent")?;
    let single = Scenario::builtin("reedman-single-worm")?;

    let (_, pointer_t) = run_one(&pointer, &dir.join("pointer"), true)?;
    let (_, tangent_t) = run_one(&tangent, &dir.join("tangent"), true)?;
    let (_, rigid_t) = run_one(&rigid(pointer.clone()), &dir.join("pointer-rigid"), true)?;
    let (_, single_t) = run_one(&single, &dir.join("single-worm"), true)?;

    // A push beyond the maximum allowable force (000 Sec. 7): 35 N for 2 s.
    let mut alarm = pointer.clone();
    alarm.name = "reedman-alarm".to_string();
    alarm.timing.duration_s = Some(20.0);
    let peak = 35.0;
    if let Some(o) = alarm.plant.operator.as_mut() {
        o.push = PushRule::Pointer;
        o.force_profile = vec![
            [0.0, 0.0],
            [0.5, 0.0],
            [1.5, 10.0],
            [8.0, 10.0],
            [9.0, peak],
            [11.0, peak],
            [12.0, 10.0],
        ];
        o.releases.clear();
    }
    let (alarm_r, alarm_t) = run_one(&alarm, &dir.join("alarm"), false)?;
    let alarm = AlarmResult {
        peak_force_n: peak,
        force_over_max_events: alarm_r
            .events
            .iter()
            .filter(|e| e.kind == "force_over_max")
            .count() as u64,
        tracking: alarm_t,
    };

    let static_test = reedman_static::compliance(&pointer)?;
    let unpowered_dual_worm = reedman_static::unpowered(&pointer, DriveKind::DualWorm)?;
    let unpowered_single_worm = reedman_static::unpowered(&single, DriveKind::SingleWorm)?;
    let tangent_outside_cone_fraction = tangent_outside_cone(&pointer)?;
    let reversal_dual_worm = reedman_reversal::reversal(&pointer, DriveKind::DualWorm)?;
    let reversal_single_worm = reedman_reversal::reversal(&single, DriveKind::SingleWorm)?;

    let mut seed_sweep = SeedSweep {
        seeds: SWEEP_SEEDS.to_vec(),
        max_error_m: Vec::new(),
        max_error_rigid_m: Vec::new(),
        lap_time_s: Vec::new(),
        motion_against_user_samples: 0,
        motion_without_user_samples: 0,
    };
    for seed in SWEEP_SEEDS {
        let mut s = pointer.clone();
        if let Some(p) = s.plant.dual_worm.as_mut() {
            p.sensors.seed = seed;
        }
        for (rigid_run, sc) in [(false, s.clone()), (true, rigid(s))] {
            let r = reedman_run::run(&sc)?;
            let t = tracking(&r, &sc)?;
            seed_sweep.motion_against_user_samples += t.motion_against_user_samples;
            seed_sweep.motion_without_user_samples += t.motion_without_user_samples;
            if rigid_run {
                seed_sweep.max_error_rigid_m.push(t.max_error_m);
            } else {
                seed_sweep.max_error_m.push(t.max_error_m);
                seed_sweep.lap_time_s.push(t.lap_time_s);
            }
        }
    }

    let hil_pointer = if hil {
        Some(hil_run(&pointer, &dir.join("pointer-hil"))?)
    } else {
        None
    };

    let runs = [&pointer_t, &tangent_t, &rigid_t, &single_t, &alarm.tracking];
    let result = ReedmanResult {
        max_error_m: pointer_t.max_error_m,
        max_x_error_m: pointer_t.max_x_error_m,
        max_y_error_m: pointer_t.max_y_error_m,
        rms_error_m: pointer_t.rms_error_m,
        lap_time_s: pointer_t.lap_time_s,
        static_deflection_x_mm_per_10n: static_test.deflection_x_mm_per_10n,
        static_deflection_y_mm_per_10n: static_test.deflection_y_mm_per_10n,
        reversal_error_single_worm_m: reversal_single_worm.peak_error_at_reversals_m,
        reversal_error_unwinding_m: reversal_dual_worm.peak_error_at_reversals_m,
        motion_against_user_samples: runs
            .iter()
            .map(|t| t.motion_against_user_samples)
            .sum::<u64>()
            + seed_sweep.motion_against_user_samples,
        motion_without_user_samples: runs
            .iter()
            .map(|t| t.motion_without_user_samples)
            .sum::<u64>()
            + seed_sweep.motion_without_user_samples,
        pointer_push: pointer_t.clone(),
        tangent_push: tangent_t,
        pointer_push_rigid: rigid_t,
        single_worm_rigid: single_t,
        alarm,
        static_test,
        reversal_dual_worm,
        reversal_single_worm,
        unpowered_dual_worm,
        unpowered_single_worm,
        tangent_outside_cone_fraction,
        seed_sweep,
        hil_pointer,
        paper: PAPER,
    };
    Ok(result)
}

/// The arm name of paper 000's runs through the daemons (never the default `arm0`).
pub const HIL_ARM_NAME: &str = "reedman-hil";

/// The pointer circle through the real daemons (arm [`HIL_ARM_NAME`]), scored from telemetry
/// (encoder-side tip) and the plant report's truth counters.
fn hil_run(s: &Scenario, dir: &Path) -> Result<HilResult, ToolError> {
    let mut s = s.clone();
    s.arm_name = HIL_ARM_NAME.to_string();
    std::fs::create_dir_all(dir).map_err(|e| ToolError::File {
        file: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    let input = dir.join("scenario-input.toml");
    std::fs::write(&input, s.to_toml_string()?).map_err(|e| ToolError::File {
        file: input.display().to_string(),
        reason: e.to_string(),
    })?;
    // A run cut short by a latched fault after a host stall measures nothing: retry.
    let mut failure = None;
    for attempt in 1..=super::runner::HIL_ATTEMPTS {
        let outcome = crate::launcher::run(&crate::launcher::RunRequest {
            scenario: Some(input.clone()),
            duration_s: None,
            out: Some(dir.to_path_buf()),
        })?;
        failure = outcome.failure;
        match &failure {
            None => break,
            Some(f) => eprintln!("armloop: reedman HIL attempt {attempt}: {f}"),
        }
    }
    if let Some(f) = failure {
        return Err(ToolError::RunFailed(format!("reedman HIL run: {f}")));
    }
    let rows = super::rows::read(dir)?;
    let (circle, _) = circle_of(&s)?;
    let mut max_e: f64 = 0.0;
    let mut first: Option<f64> = None;
    let mut last_s = 0.0;
    let mut done: f64 = 0.0;
    let lap = circle.lap_length();
    for r in &rows {
        let e = r.tip_error();
        max_e = max_e.max(e[0].hypot(e[1]));
        let sv = circle.nearest(Vec2::new(r.x_ref[0], r.x_ref[1]));
        let s0 = *first.get_or_insert(sv);
        let mut d = (sv - s0).rem_euclid(lap);
        if d < last_s - lap / 2.0 {
            d += lap;
        }
        last_s = d;
        done = done.max(d / lap);
    }
    let plant: Option<serde_json::Value> = std::fs::read_to_string(dir.join("plant-report.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let count = |key: &str| {
        plant
            .as_ref()
            .and_then(|p| p.pointer(&format!("/plant/motion/{key}")))
            .and_then(|v| v.as_u64())
    };
    Ok(HilResult {
        max_encoder_error_m: max_e,
        progress_fraction: done.min(1.0),
        motion_against_user_samples: count("motion_against_user"),
        motion_without_user_samples: count("motion_without_user"),
    })
}

fn mm(v: f64) -> String {
    format!("{:.3}", v * 1e3)
}

/// The table beside the paper's figures.
pub fn render(r: &ReedmanResult) -> String {
    let p = &r.pointer_push;
    let mut s = String::new();
    s += "\n000 Reedman & Bouazza-Marouf, guided 50 mm circle on the dual-worm arm (true tip vs P(s))\n";
    s += "  quantity                                   paper          here\n";
    s += &format!(
        "  peak |e| (mm), compliance on               < 1.6          {}\n",
        mm(r.max_error_m)
    );
    s += &format!(
        "  peak |e_x| (mm)                            <= 0.6         {}\n",
        mm(r.max_x_error_m)
    );
    s += &format!(
        "  peak |e_y| (mm)                            <= 1.5         {}\n",
        mm(r.max_y_error_m)
    );
    s += &format!(
        "  RMS |e| (mm)                               -              {}\n",
        mm(r.rms_error_m)
    );
    s += &format!(
        "  peak |e| (mm), compliance off              -              {}\n",
        mm(r.pointer_push_rigid.max_error_m)
    );
    s += &format!(
        "  static test, 10 N along y -> y (mm)        ~1.15          {:.3}\n",
        r.static_deflection_y_mm_per_10n
    );
    s += &format!(
        "  static test, 10 N along x -> x (mm)        ~0.1           {:.3}\n",
        r.static_deflection_x_mm_per_10n
    );
    s += &format!(
        "  lap time (s)                               -              {}\n",
        r.lap_time_s
            .map(|t| format!("{t:.1}"))
            .unwrap_or_else(|| "not completed".to_string())
    );
    s += &format!(
        "  lap share in {:.0} s: pointer / tangent      pointer works  {:.3} / {:.3}\n",
        p.duration_s, r.pointer_push.progress_fraction, r.tangent_push.progress_fraction
    );
    s += &format!(
        "  joint reversal test, error (mm): single / dual  no backlash  {} / {} (ratio {:.1})\n",
        mm(r.reversal_error_single_worm_m),
        mm(r.reversal_error_unwinding_m),
        r.reversal_error_single_worm_m / r.reversal_error_unwinding_m.max(1e-12)
    );
    s += &format!(
        "  circle, error near joint reversals (mm): single / dual (compliance off)   {} / {}\n",
        mm(r.single_worm_rigid.reversal_error_m),
        mm(r.pointer_push_rigid.reversal_error_m)
    );
    s += &format!(
        "  motion against / without the user          none           {} / {} periods (all runs, plant truth)\n",
        r.motion_against_user_samples, r.motion_without_user_samples
    );
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!("{}..{}", mm(lo), mm(hi))
    };
    s += &format!(
        "  peak |e| (mm) over {} noise seeds: on / off compliance                  {} / {}\n",
        r.seed_sweep.seeds.len(),
        range(&r.seed_sweep.max_error_m),
        range(&r.seed_sweep.max_error_rigid_m)
    );
    for u in [&r.unpowered_dual_worm, &r.unpowered_single_worm] {
        s += &format!(
            "  50 N unpowered, {:<11}: worm turned   none           {:.1e} rad; tip moved {} mm (compliance + backlash allow {})\n",
            u.drive,
            u.max_worm_rotation_rad,
            mm(u.max_tip_displacement_m),
            mm(u.allowed_m)
        );
    }
    s += &format!(
        "  alarm above {:.0} N                          alarm          {} force_over_max event(s)\n",
        30.0, r.alarm.force_over_max_events
    );
    s += &format!(
        "  tangent push outside eq. (1)'s cone        'no motion'    {:.0} % of the circle\n",
        r.tangent_outside_cone_fraction * 100.0
    );
    if let Some(h) = &r.hil_pointer {
        s += &format!(
            "  HIL (daemons): peak encoder-side |e| {} mm, lap share {:.3}\n",
            mm(h.max_encoder_error_m),
            h.progress_fraction
        );
    }
    s
}
