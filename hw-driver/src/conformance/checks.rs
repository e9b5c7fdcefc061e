//! The checks of the conformance suite, one function per group of clauses that one run of
//! reads can show; each starts from a fresh backend and reports into a [`ConformanceReport`].

use super::{Clause, ConformanceReport, SuiteConfig};
use crate::hardware::{sensors, Actuation, Capabilities, Hardware, ReadOutcome, Sample};
use crate::HwError;
use armloop_rt::alloc_guard::{counting_is_active, thread_rt_alloc_stats, RtSection};
use armloop_rt::{Clock, MonotonicClock};
use ipc_types::CommandMode;

/// `configure` then `activate`, as the core does; a failure leaves `clauses` unchecked.
fn bring_up<H: Hardware>(hw: &mut H, clauses: &[Clause], r: &mut ConformanceReport) -> bool {
    match hw.configure().and_then(|()| hw.activate()) {
        Ok(()) => true,
        Err(e) => {
            for &c in clauses {
                r.unchecked.push((c, format!("bring-up failed: {e}")));
            }
            false
        }
    }
}

/// A small, finite actuation in `mode`.
fn small(mode: CommandMode) -> Actuation {
    Actuation {
        mode,
        tau: [0.01, -0.005],
        motor: [0.01, -0.01, 0.005, -0.005],
        aux: [0.0; crate::hardware::AUX_LEN],
    }
}

/// Every mode the wire can name.
fn every_mode() -> impl Iterator<Item = CommandMode> {
    (0..=32).filter_map(CommandMode::from_raw)
}

/// One read on the schedule: sleeps to release `k`, reads with the time then, and returns the
/// outcome, how long `read` took and the time it returned (ns).
struct TimedRead {
    outcome: Result<ReadOutcome, HwError>,
    took_ns: u64,
    returned_ns: u64,
}

fn read_at<H: Hardware>(hw: &mut H, start_ns: u64, k: u32, cfg: &SuiteConfig) -> TimedRead {
    let mut clock = MonotonicClock;
    clock.sleep_until_ns(start_ns + u64::from(k) * cfg.period_ns);
    let before = clock.now_ns();
    let outcome = hw.read(before);
    let returned_ns = clock.now_ns();
    TimedRead {
        outcome,
        took_ns: returned_ns - before,
        returned_ns,
    }
}

pub(super) fn check_read_bounded<H: Hardware>(
    mut hw: H,
    cfg: &SuiteConfig,
    r: &mut ConformanceReport,
) {
    if !bring_up(&mut hw, &[Clause::ReadBounded], r) {
        return;
    }
    let bound = hw.capabilities().max_read_block_ns;
    let start = MonotonicClock::now();
    let fastest = (0..cfg.reads)
        .map(|k| read_at(&mut hw, start, k, cfg).took_ns)
        .min()
        .unwrap_or(0);
    if fastest > bound {
        r.violate(
            Clause::ReadBounded,
            format!(
                "the fastest of {} reads took {fastest} ns > max_read_block_ns {bound} ns",
                cfg.reads
            ),
        );
    }
}

pub(super) fn check_no_alloc<H: Hardware>(mut hw: H, cfg: &SuiteConfig, r: &mut ConformanceReport) {
    if !counting_is_active() {
        r.unchecked.push((
            Clause::NoAllocAfterActivate,
            "armloop_rt::alloc_guard::CountingAllocator is not the global allocator".to_string(),
        ));
        return;
    }
    if !bring_up(&mut hw, &[Clause::NoAllocAfterActivate], r) {
        return;
    }
    let mode = every_mode().find(|&m| hw.capabilities().modes.contains(m));
    let before = thread_rt_alloc_stats();
    {
        let _rt = RtSection::enter();
        let start = MonotonicClock::now();
        for k in 0..cfg.reads {
            let _ = read_at(&mut hw, start, k, cfg);
            if let Some(m) = mode {
                let _ = hw.write(&small(m), MonotonicClock::now());
            }
        }
        hw.safe_stop();
    }
    let after = thread_rt_alloc_stats();
    let n = (after.heap + after.pool) - (before.heap + before.pool);
    if n > 0 {
        r.violate(
            Clause::NoAllocAfterActivate,
            format!(
                "{n} allocations in {} reads, writes and a safe_stop after activate",
                cfg.reads
            ),
        );
    }
}

/// What a sample breaks of `reading-matches-capabilities`, if anything.
fn capability_mismatch(s: &Sample, caps: &Capabilities) -> Option<&'static str> {
    let r = &s.reading;
    let zero = |v: &[f64]| v.iter().all(|x| *x == 0.0);
    if r.dq.is_some() != caps.has(sensors::JOINT_VELOCITY) {
        return Some("dq is Some exactly when a velocity sensor is present");
    }
    if !caps.has(sensors::JOINT_TORQUE) && !zero(&r.tau_act) {
        return Some("tau_act is not zero without a joint torque sensor");
    }
    if !caps.has(sensors::MOTOR_CURRENT) && !zero(&r.motor_current) {
        return Some("motor_current is not zero without current sensors");
    }
    if !caps.has(sensors::HANDLE_FORCE) && !zero(&r.handle_force) {
        return Some("handle_force is not zero without a handle force sensor");
    }
    if !caps.has(sensors::DEADMAN) && r.deadman_closed {
        return Some("deadman_closed is set without a dead-man switch");
    }
    None
}

pub(super) fn check_samples<H: Hardware>(mut hw: H, cfg: &SuiteConfig, r: &mut ConformanceReport) {
    let clauses = [
        Clause::TimeNotInFuture,
        Clause::TimeMonotonic,
        Clause::YieldsSamples,
        Clause::ReadingMatchesCapabilities,
    ];
    if !bring_up(&mut hw, &clauses, r) {
        return;
    }
    let caps = hw.capabilities();
    let start = MonotonicClock::now();
    let mut last_t: Option<u64> = None;
    let mut first_sample_at: Option<u32> = None;
    let (mut future, mut backwards, mut mismatch) = (None, None, None);
    for k in 0..cfg.reads {
        let read = read_at(&mut hw, start, k, cfg);
        let Ok(ReadOutcome::Sample(s)) = read.outcome else {
            continue;
        };
        first_sample_at.get_or_insert(k);
        if s.t_ns > read.returned_ns {
            future.get_or_insert(s.t_ns - read.returned_ns);
        }
        if last_t.is_some_and(|t| s.t_ns <= t) {
            backwards.get_or_insert((last_t.unwrap_or(0), s.t_ns));
        }
        last_t = Some(s.t_ns);
        if mismatch.is_none() {
            mismatch = capability_mismatch(&s, &caps);
        }
    }
    if let Some(ahead) = future {
        r.violate(
            Clause::TimeNotInFuture,
            format!("a sample was stamped {ahead} ns after read returned"),
        );
    }
    if let Some((a, b)) = backwards {
        r.violate(
            Clause::TimeMonotonic,
            format!("a new sample at {b} ns followed one at {a} ns"),
        );
    }
    if first_sample_at.is_none_or(|k| k >= cfg.first_sample_within) {
        r.violate(
            Clause::YieldsSamples,
            format!("no sample in the first {} reads", cfg.first_sample_within),
        );
    }
    if let Some(what) = mismatch {
        r.violate(Clause::ReadingMatchesCapabilities, what.to_string());
    }
}

pub(super) fn check_modes<H: Hardware>(mut hw: H, _cfg: &SuiteConfig, r: &mut ConformanceReport) {
    if !bring_up(
        &mut hw,
        &[Clause::AcceptedModesApply, Clause::RefusedModeErrs],
        r,
    ) {
        return;
    }
    let caps = hw.capabilities();
    let modes = caps.modes;
    let _ = hw.read(MonotonicClock::now());
    // The drive's own limits of the outputs each accepted mode uses: finite and positive, or
    // the core's clamp before `write` would clamp nothing (or everything).
    let limits = caps.limits;
    for mode in every_mode().filter(|m| modes.contains(*m)) {
        let (outputs, name): (&[f64], &str) = match mode {
            CommandMode::JointTorque => (&limits.joint_torque_nm, "joint_torque_nm"),
            CommandMode::MotorTorque | CommandMode::MotorCurrent => (&limits.motor, "motor"),
        };
        if !outputs.iter().any(|l| l.is_finite() && *l > 0.0)
            || outputs.iter().any(|l| !l.is_finite() || *l < 0.0)
        {
            r.violate(
                Clause::AcceptedModesApply,
                format!("accepted mode {mode:?} has no finite positive drive limits ({name} = {outputs:?})"),
            );
        }
    }
    if modes.is_empty() {
        r.violate(
            Clause::AcceptedModesApply,
            "no command mode accepted".to_string(),
        );
    }
    for mode in every_mode() {
        let result = hw.write(&small(mode), MonotonicClock::now());
        match (modes.contains(mode), result) {
            (true, Err(e)) => r.violate(
                Clause::AcceptedModesApply,
                format!("accepted mode {mode:?} was refused: {e}"),
            ),
            (false, Ok(())) => r.violate(
                Clause::RefusedModeErrs,
                format!("mode {mode:?} is not accepted but write returned Ok"),
            ),
            (false, Err(e)) if !matches!(e, HwError::UnsupportedMode(_)) => r.violate(
                Clause::RefusedModeErrs,
                format!("mode {mode:?} was refused with {e}, not UnsupportedMode"),
            ),
            _ => {}
        }
    }
    hw.safe_stop();
}

pub(super) fn check_safe_stop<H: Hardware>(
    mut hw: H,
    _cfg: &SuiteConfig,
    r: &mut ConformanceReport,
) {
    // Panics here are caught by `run` and reported against this clause.
    hw.safe_stop();
    if !bring_up(&mut hw, &[Clause::SafeStopIdempotent], r) {
        return;
    }
    let _ = hw.read(MonotonicClock::now());
    for _ in 0..3 {
        hw.safe_stop();
    }
    if let Err(e) = hw.read(MonotonicClock::now()) {
        r.violate(
            Clause::SafeStopIdempotent,
            format!("read failed after safe_stop: {e}"),
        );
    }
    hw.deactivate();
    hw.safe_stop();
    hw.safe_stop();
}

pub(super) fn check_reactivates<H: Hardware>(
    mut hw: H,
    _cfg: &SuiteConfig,
    r: &mut ConformanceReport,
) {
    let step = |what: &str, res: Result<(), HwError>, r: &mut ConformanceReport| {
        res.map_err(|e| r.violate(Clause::Reactivates, format!("{what} failed: {e}")))
            .is_ok()
    };
    if !step("configure", hw.configure(), r) || !step("activate", hw.activate(), r) {
        return;
    }
    let _ = hw.read(MonotonicClock::now());
    if let Some(m) = every_mode().find(|&m| hw.capabilities().modes.contains(m)) {
        let _ = hw.write(&small(m), MonotonicClock::now());
    }
    hw.safe_stop();
    hw.deactivate();
    if !step("activate after deactivate", hw.activate(), r) {
        return;
    }
    if let Err(e) = hw.read(MonotonicClock::now()) {
        r.violate(
            Clause::Reactivates,
            format!("read failed after re-activation: {e}"),
        );
    }
    hw.safe_stop();
    hw.deactivate();
}
