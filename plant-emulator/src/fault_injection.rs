//! Deliberate faults for fault-injection tests of the controller side: a [`Hardware`] wrapper
//! whose sensors start reporting NaN after a number of samples.

use hw_driver::{Actuation, Capabilities, Hardware, HwError, ReadOutcome};

/// Wraps a plant; after `nan_after_reads` samples every sample has a NaN joint angle.
#[derive(Debug)]
pub struct FaultInjector<'a, H: Hardware> {
    inner: &'a mut H,
    nan_after_reads: Option<u64>,
    reads: u64,
}

impl<'a, H: Hardware> FaultInjector<'a, H> {
    /// Wraps `inner`; `None` injects nothing.
    pub fn new(inner: &'a mut H, nan_after_reads: Option<u64>) -> Self {
        Self {
            inner,
            nan_after_reads,
            reads: 0,
        }
    }
}

impl<H: Hardware> Hardware for FaultInjector<'_, H> {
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
        let mut outcome = self.inner.read(now_ns)?;
        if let ReadOutcome::Sample(s) = &mut outcome {
            self.reads += 1;
            if self.nan_after_reads.is_some_and(|n| self.reads > n) {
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
