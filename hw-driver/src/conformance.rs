//! The conformance suite of the [`Hardware`] contract: one check per MUST clause (see
//! [`crate::hardware`]), generic over the backend, run in `cargo test` against the emulator and
//! [`crate::mock::MockHardware`] today and against every real backend alike.
//!
//! ```no_run
//! # use hw_driver::{conformance, mock::MockHardware};
//! let report = conformance::run(MockHardware::new, &conformance::SuiteConfig::default());
//! assert!(report.passed(), "{report}");
//! ```
//!
//! Every check starts from a fresh backend (`make()`), so one broken clause does not hide or
//! fake another. The no-alloc check needs `armloop_rt::alloc_guard::CountingAllocator` as the
//! test binary's global allocator; without it that clause is reported unchecked, not passed.
//! Timing is checked on the fastest read of a run, never on the slowest: a host that stalls
//! a vCPU now and then must not fail a backend that keeps its bound.

use crate::hardware::{sensors, Actuation, Capabilities, Hardware, ReadOutcome, Sample};
use crate::HwError;
use armloop_rt::alloc_guard::{counting_is_active, thread_rt_alloc_stats, RtSection};
use armloop_rt::{Clock, MonotonicClock};
use ipc_types::CommandMode;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// One MUST clause of the contract.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Clause {
    /// `read` returns within `max_read_block_ns`.
    ReadBounded,
    /// `read`, `write`, `safe_stop` allocate nothing after `activate`.
    NoAllocAfterActivate,
    /// A sample's time is not after `read` returned.
    TimeNotInFuture,
    /// Each new sample is later than the previous one.
    TimeMonotonic,
    /// A healthy device yields samples.
    YieldsSamples,
    /// Absent sensors read zero; `dq` is `Some` exactly with a velocity sensor.
    ReadingMatchesCapabilities,
    /// Every accepted mode applies without error (and there is one).
    AcceptedModesApply,
    /// A mode not accepted is refused with `UnsupportedMode`.
    RefusedModeErrs,
    /// `safe_stop` never panics, in any state, however often; reads work after it.
    SafeStopIdempotent,
    /// `configure`, `activate` succeed; `activate` succeeds again after `deactivate`.
    Reactivates,
}

impl Clause {
    /// Every clause, in the order the suite checks them.
    pub const ALL: [Clause; 10] = [
        Clause::ReadBounded,
        Clause::NoAllocAfterActivate,
        Clause::TimeNotInFuture,
        Clause::TimeMonotonic,
        Clause::YieldsSamples,
        Clause::ReadingMatchesCapabilities,
        Clause::AcceptedModesApply,
        Clause::RefusedModeErrs,
        Clause::SafeStopIdempotent,
        Clause::Reactivates,
    ];

    /// The clause's name in the contract.
    pub fn as_str(self) -> &'static str {
        match self {
            Clause::ReadBounded => "read-bounded",
            Clause::NoAllocAfterActivate => "no-alloc",
            Clause::TimeNotInFuture => "time-not-in-future",
            Clause::TimeMonotonic => "time-monotonic",
            Clause::YieldsSamples => "yields-samples",
            Clause::ReadingMatchesCapabilities => "reading-matches-capabilities",
            Clause::AcceptedModesApply => "accepted-modes-apply",
            Clause::RefusedModeErrs => "refused-mode-errs",
            Clause::SafeStopIdempotent => "safe-stop-idempotent",
            Clause::Reactivates => "reactivates",
        }
    }
}

/// A clause broken, with what was seen.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Which clause.
    pub clause: Clause,
    /// What the suite saw.
    pub detail: String,
}

/// The suite's verdict.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ConformanceReport {
    /// Clauses broken.
    pub violations: Vec<Violation>,
    /// Clauses the suite could not check (and why).
    pub unchecked: Vec<(Clause, String)>,
}

impl ConformanceReport {
    /// True if every clause was checked and none was broken.
    pub fn passed(&self) -> bool {
        self.violations.is_empty() && self.unchecked.is_empty()
    }

    /// The clauses broken, sorted, each once.
    pub fn violated(&self) -> Vec<Clause> {
        let mut v: Vec<Clause> = self.violations.iter().map(|v| v.clause).collect();
        v.sort();
        v.dedup();
        v
    }

    fn violate(&mut self, clause: Clause, detail: String) {
        self.violations.push(Violation { clause, detail });
    }
}

impl std::fmt::Display for ConformanceReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for v in &self.violations {
            writeln!(f, "violated {}: {}", v.clause.as_str(), v.detail)?;
        }
        for (c, why) in &self.unchecked {
            writeln!(f, "unchecked {}: {why}", c.as_str())?;
        }
        Ok(())
    }
}

/// How the suite drives a backend.
#[derive(Debug, Clone, Copy)]
pub struct SuiteConfig {
    /// The schedule reads are made on (ns): the backend's tick period.
    pub period_ns: u64,
    /// Reads per timed run.
    pub reads: u32,
    /// Reads within which a healthy device must yield its first sample.
    pub first_sample_within: u32,
}

impl Default for SuiteConfig {
    fn default() -> Self {
        Self {
            period_ns: 1_000_000,
            reads: 40,
            first_sample_within: 5,
        }
    }
}

/// Runs every check against fresh backends from `make`.
pub fn run<H: Hardware>(make: impl Fn() -> H, cfg: &SuiteConfig) -> ConformanceReport {
    let mut report = ConformanceReport::default();
    let checks: [(&[Clause], Check<H>); 6] = [
        (&[Clause::ReadBounded], check_read_bounded),
        (&[Clause::NoAllocAfterActivate], check_no_alloc),
        (
            &[
                Clause::TimeNotInFuture,
                Clause::TimeMonotonic,
                Clause::YieldsSamples,
                Clause::ReadingMatchesCapabilities,
            ],
            check_samples,
        ),
        (
            &[Clause::AcceptedModesApply, Clause::RefusedModeErrs],
            check_modes,
        ),
        (&[Clause::SafeStopIdempotent], check_safe_stop),
        (&[Clause::Reactivates], check_reactivates),
    ];
    for (clauses, check) in checks {
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let mut part = ConformanceReport::default();
            check(make(), cfg, &mut part);
            part
        }));
        match outcome {
            Ok(part) => {
                report.violations.extend(part.violations);
                report.unchecked.extend(part.unchecked);
            }
            Err(_) => {
                for &c in clauses {
                    report.violate(c, "the backend panicked during this check".to_string());
                }
            }
        }
    }
    report
}

type Check<H> = fn(H, &SuiteConfig, &mut ConformanceReport);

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

fn check_read_bounded<H: Hardware>(mut hw: H, cfg: &SuiteConfig, r: &mut ConformanceReport) {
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

fn check_no_alloc<H: Hardware>(mut hw: H, cfg: &SuiteConfig, r: &mut ConformanceReport) {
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

fn check_samples<H: Hardware>(mut hw: H, cfg: &SuiteConfig, r: &mut ConformanceReport) {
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

fn check_modes<H: Hardware>(mut hw: H, _cfg: &SuiteConfig, r: &mut ConformanceReport) {
    if !bring_up(
        &mut hw,
        &[Clause::AcceptedModesApply, Clause::RefusedModeErrs],
        r,
    ) {
        return;
    }
    let modes = hw.capabilities().modes;
    let _ = hw.read(MonotonicClock::now());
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

fn check_safe_stop<H: Hardware>(mut hw: H, _cfg: &SuiteConfig, r: &mut ConformanceReport) {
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

fn check_reactivates<H: Hardware>(mut hw: H, _cfg: &SuiteConfig, r: &mut ConformanceReport) {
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
