//! Deliberate faults for fault-injection tests: a [`Hardware`] wrapper whose sensors start
//! reporting NaN after a number of samples (tests of the controller side), or that panics in
//! its physics (finding 7), and a side thread that panics (a panic off the loop thread). The
//! plant binary wraps its plant in it only when a hidden injection flag is given, and
//! [`FaultInjector::new`] refuses every backend that is not declared emulated (finding 12,
//! `hw_driver::allow_injection`).

use hw_driver::{Actuation, Capabilities, Hardware, HwError, InjectionRefused, ReadOutcome};

/// Where an injected plant panic happens.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum PlantPanicSite {
    /// In the hardware's `read`, where the emulator integrates its physics (the loop thread).
    #[default]
    Physics,
    /// In a thread of its own, not the loop (as a panic of the peer-watch thread would be).
    Thread,
}

/// What to inject; the default injects nothing.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct InjectionPlan {
    /// After this many samples every sample has a NaN joint angle.
    pub nan_sensor_after_reads: Option<u64>,
    /// Panic after this many ticks (where `panic_in` says).
    pub panic_after_ticks: Option<u64>,
    /// Where the panic happens.
    pub panic_in: PlantPanicSite,
}

impl InjectionPlan {
    /// The flags this plan sets, as the command line names them.
    pub fn flags(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.nan_sensor_after_reads.is_some() {
            v.push("--inject-nan-sensor-after");
        }
        if self.panic_after_ticks.is_some() {
            v.push("--inject-panic-after");
        }
        v
    }

    /// True if the plan injects nothing.
    pub fn is_empty(&self) -> bool {
        self.flags().is_empty()
    }

    /// Starts the side thread of a `--inject-panic-in thread` plan: it panics once
    /// `panic_after_ticks` periods of `period_ns` have passed.
    pub fn start_side_panic(&self, period_ns: u64) -> Result<(), armloop_rt::RtError> {
        let (Some(n), PlantPanicSite::Thread) = (self.panic_after_ticks, self.panic_in) else {
            return Ok(());
        };
        std::thread::Builder::new()
            .name("plant-injected".to_string())
            .spawn(move || {
                std::thread::sleep(std::time::Duration::from_nanos(n.saturating_mul(period_ns)));
                panic!("injected panic in a plant thread that is not the loop");
            })
            .map_err(armloop_rt::RtError::Thread)?;
        Ok(())
    }
}

/// Wraps a plant and applies an [`InjectionPlan`] to it.
#[derive(Debug)]
pub struct FaultInjector<'a, H: Hardware + ?Sized> {
    inner: &'a mut H,
    plan: InjectionPlan,
    reads: u64,
}

impl<'a, H: Hardware + ?Sized> FaultInjector<'a, H> {
    /// Wraps `inner`, or refuses if `plan` injects anything into a backend that is not
    /// declared emulated.
    pub fn new(inner: &'a mut H, plan: InjectionPlan) -> Result<Self, InjectionRefused> {
        hw_driver::allow_injection(inner.backend_kind(), &plan.flags())?;
        Ok(Self {
            inner,
            plan,
            reads: 0,
        })
    }
}

impl<H: Hardware + ?Sized> Hardware for FaultInjector<'_, H> {
    fn capabilities(&self) -> Capabilities {
        self.inner.capabilities()
    }

    fn configure(&mut self) -> Result<(), HwError> {
        self.inner.configure()
    }

    fn activate(&mut self) -> Result<(), HwError> {
        self.inner.activate()
    }

    fn deactivate(&mut self) {
        self.inner.deactivate();
    }

    fn read(&mut self, now_ns: u64) -> Result<ReadOutcome, HwError> {
        if self.plan.panic_in == PlantPanicSite::Physics
            && self.plan.panic_after_ticks.is_some_and(|n| self.reads >= n)
        {
            panic!("injected panic in the plant's physics");
        }
        let mut outcome = self.inner.read(now_ns)?;
        if let ReadOutcome::Sample(s) = &mut outcome {
            self.reads += 1;
            if self
                .plan
                .nan_sensor_after_reads
                .is_some_and(|n| self.reads > n)
            {
                s.reading.q[0] = f64::NAN;
            }
        }
        Ok(outcome)
    }

    fn write(&mut self, actuation: &Actuation, now_ns: u64) -> Result<(), HwError> {
        self.inner.write(actuation, now_ns)
    }

    fn safe_stop(&mut self) {
        self.inner.safe_stop();
    }

    fn backend_kind(&self) -> hw_driver::BackendKind {
        self.inner.backend_kind()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hw_driver::mock::MockHardware;

    #[test]
    fn f12_injection_is_refused_for_a_real_backend() {
        // The mock declares no backend kind, as a real driver's backend would not: real.
        let mut mock = MockHardware::new();
        let plan = InjectionPlan {
            nan_sensor_after_reads: Some(10),
            ..InjectionPlan::default()
        };
        let err = FaultInjector::new(&mut mock, plan).expect_err("injection into a real backend");
        assert!(
            err.to_string().contains("--inject-nan-sensor-after"),
            "the refusal names no flag: {err}"
        );
        let panic_plan = InjectionPlan {
            panic_after_ticks: Some(10),
            ..InjectionPlan::default()
        };
        assert!(FaultInjector::new(&mut mock, panic_plan).is_err());
        // The emulator's plants are declared emulated: they take the same plan.
        let s = scenarios::Scenario::builtin(scenarios::DEFAULT_SCENARIO).unwrap();
        let mut plant = crate::registry::build(&s).unwrap();
        assert!(FaultInjector::new(&mut plant, plan).is_ok());
    }
}
