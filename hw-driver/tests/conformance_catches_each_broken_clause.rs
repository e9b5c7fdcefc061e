//! The conformance suite passes the mock backend and catches each MUST clause of the
//! `Hardware` contract broken: one deliberately broken mock per clause, each failing the suite
//! on exactly that clause.

use armloop_rt::alloc_guard::CountingAllocator;
use hw_driver::conformance::{self, Clause, SuiteConfig};
use hw_driver::mock::{MockHardware, MOCK_CAPABILITIES};
use hw_driver::{sensors, Actuation, Capabilities, Hardware, HwError, ReadOutcome, Severity};

// The no-alloc clause is checked with the counting allocator, as in the daemons.
#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Which clause a [`Broken`] mock breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fault {
    /// `read` sleeps far past `max_read_block_ns` every time.
    SlowRead,
    /// `read` allocates every time.
    AllocatingRead,
    /// Samples are stamped one second ahead.
    FutureStamp,
    /// Every sample carries the first sample's time.
    StuckStamp,
    /// `read` never has a new sample.
    NeverSamples,
    /// No torque sensor declared, but `tau_act` reads 0.5 N m.
    PhantomGauge,
    /// Declares joint torques and refuses them (other modes as the mock does).
    RefusesOwnMode,
    /// Declares joint torques only and takes any mode.
    AcceptsAnyMode,
    /// Declares no drive limit for the joint torques it takes (infinite).
    UnlimitedDrive,
    /// Panics when `safe_stop` is called while already stopped.
    PanickyStop,
    /// `activate` works once only.
    OneShotActivate,
}

/// The mock with one fault.
struct Broken {
    inner: MockHardware,
    fault: Fault,
    first_t: Option<u64>,
    stopped: bool,
    activations: u32,
    leak: Vec<Vec<u64>>,
}

impl Broken {
    fn new(fault: Fault) -> Self {
        Self {
            inner: MockHardware::new(),
            fault,
            first_t: None,
            stopped: false,
            activations: 0,
            leak: Vec::new(),
        }
    }
}

impl Hardware for Broken {
    fn capabilities(&self) -> Capabilities {
        let mut caps = MOCK_CAPABILITIES;
        if self.fault == Fault::PhantomGauge {
            caps.sensors &= !sensors::JOINT_TORQUE;
        }
        if self.fault == Fault::UnlimitedDrive {
            caps.limits.joint_torque_nm = [f64::INFINITY; 2];
        }
        caps
    }

    fn configure(&mut self) -> Result<(), HwError> {
        self.inner.configure()
    }

    fn activate(&mut self) -> Result<(), HwError> {
        self.activations += 1;
        if self.fault == Fault::OneShotActivate && self.activations > 1 {
            return Err(HwError::Lifecycle("this drive can be enabled once"));
        }
        self.stopped = false;
        self.inner.activate()
    }

    fn deactivate(&mut self) {
        self.inner.deactivate();
    }

    fn read(&mut self, now_ns: u64) -> Result<ReadOutcome, HwError> {
        match self.fault {
            Fault::SlowRead => std::thread::sleep(std::time::Duration::from_nanos(
                4 * MOCK_CAPABILITIES.max_read_block_ns,
            )),
            Fault::AllocatingRead => self.leak.push(vec![now_ns]),
            Fault::NeverSamples => return Ok(ReadOutcome::NoNewSample),
            _ => {}
        }
        let mut outcome = self.inner.read(now_ns)?;
        if let ReadOutcome::Sample(s) = &mut outcome {
            let first = *self.first_t.get_or_insert(s.t_ns);
            match self.fault {
                Fault::FutureStamp => s.t_ns += 1_000_000_000,
                Fault::StuckStamp => s.t_ns = first,
                Fault::PhantomGauge => s.reading.tau_act = [0.5, 0.5],
                _ => {}
            }
        }
        Ok(outcome)
    }

    fn write(&mut self, actuation: &Actuation, now_ns: u64) -> Result<(), HwError> {
        self.stopped = false;
        match self.fault {
            Fault::RefusesOwnMode if MOCK_CAPABILITIES.modes.contains(actuation.mode) => {
                Err(HwError::ActuatorWrite {
                    severity: Severity::Transient,
                    what: "refuses the mode it declares",
                })
            }
            Fault::AcceptsAnyMode => Ok(()),
            _ => self.inner.write(actuation, now_ns),
        }
    }

    fn safe_stop(&mut self) {
        if self.fault == Fault::PanickyStop {
            assert!(!self.stopped, "safe_stop called while already stopped");
        }
        self.stopped = true;
        self.inner.safe_stop();
    }
}

fn suite() -> SuiteConfig {
    SuiteConfig {
        reads: 20,
        ..SuiteConfig::default()
    }
}

#[test]
fn the_mock_keeps_every_clause() {
    let report = conformance::run(MockHardware::new, &suite());
    assert!(report.passed(), "{report}");
}

#[test]
fn each_broken_mock_fails_exactly_its_clause() {
    let cases = [
        (Fault::SlowRead, Clause::ReadBounded),
        (Fault::AllocatingRead, Clause::NoAllocAfterActivate),
        (Fault::FutureStamp, Clause::TimeNotInFuture),
        (Fault::StuckStamp, Clause::TimeMonotonic),
        (Fault::NeverSamples, Clause::YieldsSamples),
        (Fault::PhantomGauge, Clause::ReadingMatchesCapabilities),
        (Fault::RefusesOwnMode, Clause::AcceptedModesApply),
        (Fault::UnlimitedDrive, Clause::AcceptedModesApply),
        (Fault::AcceptsAnyMode, Clause::RefusedModeErrs),
        (Fault::PanickyStop, Clause::SafeStopIdempotent),
        (Fault::OneShotActivate, Clause::Reactivates),
    ];
    // One broken mock per clause, no clause left out.
    let mut covered: Vec<Clause> = cases.iter().map(|c| c.1).collect();
    covered.sort();
    covered.dedup();
    assert_eq!(covered, Clause::ALL.to_vec());
    for (fault, clause) in cases {
        let report = conformance::run(|| Broken::new(fault), &suite());
        assert_eq!(
            report.violated(),
            vec![clause],
            "{fault:?} should break {} only:\n{report}",
            clause.as_str()
        );
        assert!(report.unchecked.is_empty(), "{fault:?}:\n{report}");
    }
}
