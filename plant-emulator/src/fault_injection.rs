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
