//! Deliberate faults for fault-injection tests of the controller side: a [`Hardware`] wrapper
//! whose sensors start reporting NaN after a number of reads.

use hw_driver::{Actuation, Hardware, HwError, SensorReading};

/// Wraps a plant; after `nan_after_reads` reads every reading has a NaN joint angle.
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
    fn read(&mut self, now_ns: u64) -> Result<SensorReading, HwError> {
        let mut r = self.inner.read(now_ns)?;
        self.reads += 1;
        if self.nan_after_reads.is_some_and(|n| self.reads > n) {
            r.q[0] = f64::NAN;
        }
        Ok(r)
    }

    fn write(&mut self, actuation: &Actuation, now_ns: u64) -> Result<(), HwError> {
        self.inner.write(actuation, now_ns)
    }

    fn safe_stop(&mut self) {
        self.inner.safe_stop();
    }
}
