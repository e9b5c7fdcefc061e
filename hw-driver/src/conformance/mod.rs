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

mod checks;

use crate::hardware::Hardware;
use checks::{
    check_modes, check_no_alloc, check_reactivates, check_read_bounded, check_safe_stop,
    check_samples,
};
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

    pub(crate) fn violate(&mut self, clause: Clause, detail: String) {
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
