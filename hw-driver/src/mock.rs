//! [`MockHardware`]: the smallest backend that keeps the whole [`Hardware`] contract, for
//! tests of the driver core and as the reference the conformance suite is checked against.
//!
//! The plant is two decoupled unit-inertia joints (q̈ = τ, 1 kg m², no gravity) integrated
//! over the time between reads; it takes joint torques only, has joint velocity sensors and
//! nothing else, and brakes by stopping the joints. [`MockProbe`] lets a test watch the
//! lifecycle calls from outside, also after the mock moved into a [`crate::DriverCore`] or
//! the core panicked. [`MockHardware::fail_reads`] scripts read errors of either severity.

use crate::error::{HwError, Severity};
use crate::hardware::{
    sensors, Actuation, ActuatorLimits, Capabilities, Hardware, ModeSet, ReadOutcome, Sample,
    SensorReading,
};
use ipc_types::CommandMode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Counts of the calls a [`MockHardware`] received (shared; atomics, so no lock).
#[derive(Debug, Default)]
pub struct MockProbe {
    /// `configure` calls.
    pub configures: AtomicU64,
    /// `activate` calls.
    pub activates: AtomicU64,
    /// `deactivate` calls.
    pub deactivates: AtomicU64,
    /// `read` calls.
    pub reads: AtomicU64,
    /// `write` calls that applied an actuation.
    pub writes: AtomicU64,
    /// `safe_stop` calls.
    pub safe_stops: AtomicU64,
}

impl MockProbe {
    /// One counter's value.
    pub fn get(counter: &AtomicU64) -> u64 {
        counter.load(Ordering::Relaxed)
    }
}

fn bump(counter: &AtomicU64) {
    counter.fetch_add(1, Ordering::Relaxed);
}

/// The mock backend (see the module documentation).
#[derive(Debug, Clone)]
pub struct MockHardware {
    q: [f64; 2],
    dq: [f64; 2],
    tau: [f64; 2],
    braked: bool,
    last_t_ns: Option<u64>,
    /// Read errors from this read (1-based) on, of this severity.
    failing_reads: Option<(u64, Severity)>,
    probe: Arc<MockProbe>,
}

impl Default for MockHardware {
    fn default() -> Self {
        Self::new()
    }
}

impl MockHardware {
    /// The mock at rest at q = 0, braked.
    pub fn new() -> Self {
        Self {
            q: [0.0; 2],
            dq: [0.0; 2],
            tau: [0.0; 2],
            braked: true,
            last_t_ns: None,
            failing_reads: None,
            probe: Arc::new(MockProbe::default()),
        }
    }

    /// From read number `from` (1-based) on, every read fails with `severity`.
    pub fn fail_reads(mut self, from: u64, severity: Severity) -> Self {
        self.failing_reads = Some((from, severity));
        self
    }

    /// The shared call counters.
    pub fn probe(&self) -> Arc<MockProbe> {
        Arc::clone(&self.probe)
    }

    /// The torque being applied (N m; zero while braked).
    pub fn applied_tau(&self) -> [f64; 2] {
        if self.braked {
            [0.0; 2]
        } else {
            self.tau
        }
    }

    /// True while braked.
    pub fn braked(&self) -> bool {
        self.braked
    }

    fn advance(&mut self, dt: f64) {
        let tau = self.applied_tau();
        for ((q, dq), tau) in self.q.iter_mut().zip(self.dq.iter_mut()).zip(tau) {
            *dq += tau * dt;
            *q += *dq * dt;
        }
    }
}

/// The mock's capabilities: joint torques; joint angles and velocities.
pub const MOCK_CAPABILITIES: Capabilities = Capabilities {
    modes: ModeSet::only(CommandMode::JointTorque),
    sensors: sensors::JOINT_VELOCITY,
    max_read_block_ns: 100_000,
    // A test rig's drive rating: 1 N m per joint (the motor outputs are unused).
    limits: ActuatorLimits {
        joint_torque_nm: [1.0; 2],
        motor: [0.0; 4],
    },
};

impl Hardware for MockHardware {
    fn capabilities(&self) -> Capabilities {
        MOCK_CAPABILITIES
    }

    fn configure(&mut self) -> Result<(), HwError> {
        bump(&self.probe.configures);
        Ok(())
    }

    fn activate(&mut self) -> Result<(), HwError> {
        bump(&self.probe.activates);
        self.braked = true;
        Ok(())
    }

    fn deactivate(&mut self) {
        bump(&self.probe.deactivates);
        self.braked = true;
    }

    fn read(&mut self, now_ns: u64) -> Result<ReadOutcome, HwError> {
        bump(&self.probe.reads);
        let n = MockProbe::get(&self.probe.reads);
        if let Some((from, severity)) = self.failing_reads {
            if n >= from {
                return Err(HwError::SensorRead {
                    severity,
                    what: "scripted mock read error",
                });
            }
        }
        match self.last_t_ns {
            Some(last) if now_ns <= last => return Ok(ReadOutcome::NoNewSample),
            Some(last) => self.advance((now_ns - last) as f64 * 1e-9),
            None => {}
        }
        self.last_t_ns = Some(now_ns);
        Ok(ReadOutcome::Sample(Sample {
            t_ns: now_ns,
            reading: SensorReading {
                q: self.q,
                dq: Some(self.dq),
                applied_tau: self.applied_tau(),
                ..SensorReading::default()
            },
        }))
    }

    fn write(&mut self, actuation: &Actuation, _now_ns: u64) -> Result<(), HwError> {
        if !MOCK_CAPABILITIES.modes.contains(actuation.mode) {
            return Err(HwError::UnsupportedMode(
                "the mock takes joint torques (mode JointTorque) only",
            ));
        }
        bump(&self.probe.writes);
        self.tau = actuation.tau;
        self.braked = false;
        Ok(())
    }

    fn safe_stop(&mut self) {
        bump(&self.probe.safe_stops);
        self.braked = true;
        self.dq = [0.0; 2];
    }
}
