//! The seam between the driver core and a plant: the [`Hardware`] trait, its contract, and the
//! plain data that crosses it (capabilities, samples, actuations).
//!
//! # The contract (checked by [`crate::conformance`] for every backend)
//!
//! The driver core calls, on one thread: `configure` → `activate` → (`read`, `write` |
//! `safe_stop`)* → `safe_stop` → `deactivate`, and `safe_stop` on every way out, a panic
//! included. An implementation:
//!
//! * **read-bounded** — `read` MUST return within [`Capabilities::max_read_block_ns`]: it may
//!   block only on its own device transfer (a bus frame, an ADC conversion), never on another
//!   process, a lock shared with a non-real-time thread, or a timer of its own. The driver
//!   core keeps the schedule; a backend that waits for the next tick breaks it.
//! * **no-alloc** — after `activate` returned, `read`, `write` and `safe_stop` MUST NOT
//!   allocate (every buffer is sized in `configure`): a heap call can take a lock and page-fault
//!   on the real-time thread.
//! * **time-not-in-future** — a [`Sample`]'s `t_ns` is the CLOCK_MONOTONIC time (ns) at which
//!   the sensors were sampled, and MUST NOT lie after the time `read` returns: the controller
//!   ages its data and measures the round trip from it.
//! * **time-monotonic** — each new sample's `t_ns` MUST be later than the previous one's;
//!   a repeated or older sample is [`ReadOutcome::NoNewSample`], never a sample.
//! * **yields-samples** — read on the driver's schedule, a healthy device MUST yield a sample
//!   within a few periods (a device that only ever says "no new sample" is dead, not idle).
//! * **reading-matches-capabilities** — a sensor not in [`Capabilities::sensors`] MUST read
//!   exactly zero (`dq` = `None` without a velocity sensor), so that its absence shows on the
//!   wire as a missing status bit and never as a plausible 0 N.
//! * **accepted-modes-apply** — [`Capabilities::modes`] MUST list at least one mode, and a
//!   finite, small actuation in every listed mode MUST be applied without error; the drive's
//!   [`Capabilities::limits`] of the outputs a listed mode uses MUST be finite and not
//!   negative, at least one of them positive (the core clamps every actuation to them).
//! * **refused-mode-errs** — `write` in a mode not listed MUST return
//!   [`HwError::UnsupportedMode`] and apply nothing (the core refuses such commands before
//!   `write`; this is defence in depth for a backend used without the core).
//! * **safe-stop-idempotent** — `safe_stop` MUST NOT panic, in any lifecycle state (before
//!   `configure`, after `deactivate`), however often it is called in a row; the device stays
//!   readable after it. It cannot fail: it is the last thing done on the way out.
//! * **reactivates** — `configure` and `activate` MUST succeed on a healthy device, and
//!   `activate` MUST succeed again after `deactivate` (a drive that was disabled is enabled
//!   again without restarting the process, as a CiA 402 drive's state machine allows).
//!
//! Errors carry a [`Severity`]: a transient one is counted by the core and the tick goes on;
//! a fatal one safe-stops the hardware and ends the driver.

use crate::error::HwError;
use crate::options::BackendKind;
use ipc_types::CommandMode;

/// Bits of [`Capabilities::sensors`]: which sensors the hardware has.
pub mod sensors {
    /// Joint velocity sensors (tachometers): [`super::SensorReading::dq`] is `Some`.
    pub const JOINT_VELOCITY: u32 = 1 << 0;
    /// Joint torque sensors (strain gauges): [`super::SensorReading::tau_act`].
    pub const JOINT_TORQUE: u32 = 1 << 1;
    /// Motor armature current sensors: [`super::SensorReading::motor_current`].
    pub const MOTOR_CURRENT: u32 = 1 << 2;
    /// A force sensor at the handle: [`super::SensorReading::handle_force`].
    pub const HANDLE_FORCE: u32 = 1 << 3;
    /// A dead-man switch at the handle: [`super::SensorReading::deadman_closed`].
    pub const DEADMAN: u32 = 1 << 4;
    /// Every bit defined above.
    pub const ALL: u32 = JOINT_VELOCITY | JOINT_TORQUE | MOTOR_CURRENT | HANDLE_FORCE | DEADMAN;
}

/// A set of [`CommandMode`]s (bit `1 << mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ModeSet(u32);

impl ModeSet {
    /// The empty set.
    pub const NONE: Self = Self(0);

    /// The set holding only `mode`.
    pub const fn only(mode: CommandMode) -> Self {
        Self(1 << mode as u32)
    }

    /// This set plus `mode`.
    pub const fn with(self, mode: CommandMode) -> Self {
        Self(self.0 | 1 << mode as u32)
    }

    /// True if `mode` is in the set.
    pub const fn contains(self, mode: CommandMode) -> bool {
        self.0 & (1 << mode as u32) != 0
    }

    /// True if no mode is in the set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
}

/// What a backend can do, fixed from `configure` on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capabilities {
    /// Command modes `write` accepts; the core refuses any other (counted invalid, brake).
    pub modes: ModeSet,
    /// [`sensors`] bits of the sensors present.
    pub sensors: u32,
    /// Longest `read` may block (ns), its own device transfer included (see the contract).
    pub max_read_block_ns: u64,
    /// The drive's own actuator limits: the core clamps every actuation to them before
    /// `write`, whatever the controller asked for.
    pub limits: ActuatorLimits,
}

/// The largest magnitude the drive delivers per output, in the units of the mode that uses
/// it (each from the plant's own config: a drive's rating, not a controller's wish).
///
/// Clamped, not refused: a drive at its limit saturates (its current loop can deliver no
/// more), and that is what a real one does with an over-limit reference. Saturation keeps the
/// arm under the controller's closed loop, which sees the applied torque in the next sensor
/// frame and whose own watchdog judges its demands; braking instead would turn every
/// transient that touches the rating into a stop. A command that is nonsense, not merely
/// large, is refused earlier by frame validation (NaN, out of range) and brakes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorLimits {
    /// |tau| per joint (N m) in [`CommandMode::JointTorque`].
    pub joint_torque_nm: [f64; 2],
    /// |motor| per motor in [`CommandMode::MotorTorque`] (N m) or
    /// [`CommandMode::MotorCurrent`] (A), whichever mode the backend takes.
    pub motor: [f64; 4],
}

impl ActuatorLimits {
    /// `a` clamped to these limits, and whether anything was clamped.
    pub fn clamp(&self, a: &Actuation) -> (Actuation, bool) {
        let mut out = *a;
        let mut clamped = false;
        let mut cut = |v: &mut f64, lim: f64| {
            let c = v.clamp(-lim, lim);
            clamped |= c != *v;
            *v = c;
        };
        match a.mode {
            CommandMode::JointTorque => {
                for (v, &lim) in out.tau.iter_mut().zip(&self.joint_torque_nm) {
                    cut(v, lim);
                }
            }
            CommandMode::MotorTorque | CommandMode::MotorCurrent => {
                for (v, &lim) in out.motor.iter_mut().zip(&self.motor) {
                    cut(v, lim);
                }
            }
        }
        (out, clamped)
    }
}

impl Capabilities {
    /// True if every sensor in `bits` is present.
    pub fn has(&self, bits: u32) -> bool {
        self.sensors & bits == bits
    }
}

/// Everything the sensors report at one instant (SI units, frame A). A sensor the hardware
/// lacks reads zero here; [`Capabilities::sensors`] says which are real.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorReading {
    /// Joint angles from the encoders (rad, quantized as the encoders report them).
    pub q: [f64; 2],
    /// Measured joint velocities (rad/s), if the hardware has velocity sensors.
    pub dq: Option<[f64; 2]>,
    /// Link torques from joint torque sensors (N m).
    pub tau_act: [f64; 2],
    /// Motor armature currents (A).
    pub motor_current: [f64; 4],
    /// User force at the handle (N).
    pub handle_force: [f64; 2],
    /// The handle's dead-man switch is closed.
    pub deadman_closed: bool,
    /// Joint torques applied during the last period (N m).
    pub applied_tau: [f64; 2],
}

/// One sample, stamped by the hardware itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// CLOCK_MONOTONIC time of the sampling (ns); see the contract.
    pub t_ns: u64,
    /// What the sensors said.
    pub reading: SensorReading,
}

/// What one `read` found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReadOutcome {
    /// A new sample.
    Sample(Sample),
    /// Nothing new since the last sample (a bus frame that did not arrive this period, an
    /// emulator asked again within the same period). The core publishes no sensor frame.
    NoNewSample,
}

impl ReadOutcome {
    /// The sample, if there is one.
    pub fn sample(self) -> Option<Sample> {
        match self {
            Self::Sample(s) => Some(s),
            Self::NoNewSample => None,
        }
    }
}

/// Auxiliary outputs a plant may take beside its torques.
pub const AUX_LEN: usize = 2;

/// One validated actuation to apply until the next one (zero-order hold).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// How to read `tau` / `motor`.
    pub mode: CommandMode,
    /// Joint torques (N m) in [`CommandMode::JointTorque`].
    pub tau: [f64; 2],
    /// Motor torques (N m) in [`CommandMode::MotorTorque`], motor currents (A) in
    /// [`CommandMode::MotorCurrent`].
    pub motor: [f64; 4],
    /// Plant-specific auxiliary outputs, carried opaquely from the command frame's `pointer`
    /// field; the generic layer never reads them. Meaning per plant: the dual-worm rig (paper
    /// 000) takes the unit vector (x, y) in which the user should push the handle (zero: none)
    /// for its direction indicator; the rigid arm and the Micro-Box rig ignore them. A fixed
    /// array (not a per-plant type) keeps `Actuation` `Copy` and allocation-free and keeps the
    /// core free of a plant type parameter; the meaning is the pair plant ↔ law's business.
    pub aux: [f64; AUX_LEN],
}

/// A plant the driver core can serve: the emulator, or a real arm's I/O. See the module
/// documentation for the contract every method is bound by.
pub trait Hardware {
    /// What this backend can do. Called after `configure`; MUST NOT change afterwards.
    fn capabilities(&self) -> Capabilities;

    /// Opens and sizes everything (buses, buffers). May allocate and block.
    fn configure(&mut self) -> Result<(), HwError> {
        Ok(())
    }

    /// Enables the drive (torque enable; CiA 402: to "operation enabled"), braked until the
    /// first `write`. May block, but not allocate.
    fn activate(&mut self) -> Result<(), HwError> {
        Ok(())
    }

    /// Disables the drive after a `safe_stop` (torque off). Infallible, like `safe_stop`.
    fn deactivate(&mut self) {}

    /// Samples every sensor. `now_ns` is the driver's current time (CLOCK_MONOTONIC on the
    /// daemon, the simulated clock offline): an emulator advances its physics to it; a real
    /// backend may use it to tell a stale bus frame. See the contract for what it may block
    /// on and what time it reports.
    fn read(&mut self, now_ns: u64) -> Result<ReadOutcome, HwError>;

    /// Applies one validated actuation from `now_ns` on, in a mode from
    /// [`Capabilities::modes`].
    fn write(&mut self, actuation: &Actuation, now_ns: u64) -> Result<(), HwError>;

    /// Brake / zero torque. Called on command timeout, invalid commands, shutdown and panic;
    /// idempotent, must not fail.
    fn safe_stop(&mut self);

    /// What this backend drives; only an [`BackendKind::Emulated`] one takes fault injection.
    /// The default is real, so a backend that does not say refuses injection.
    fn backend_kind(&self) -> BackendKind {
        BackendKind::Real
    }
}

/// Forwards every call of [`Hardware`] to the backend a smart pointer or reference holds
/// (one list of forwards, so a clause added to the trait cannot be forgotten in one of them).
macro_rules! forward_hardware {
    ($(#[$doc:meta])* $ty:ty) => {
        $(#[$doc])*
        impl<H: Hardware + ?Sized> Hardware for $ty {
            fn capabilities(&self) -> Capabilities {
                (**self).capabilities()
            }

            fn configure(&mut self) -> Result<(), HwError> {
                (**self).configure()
            }

            fn activate(&mut self) -> Result<(), HwError> {
                (**self).activate()
            }

            fn deactivate(&mut self) {
                (**self).deactivate();
            }

            fn read(&mut self, now_ns: u64) -> Result<ReadOutcome, HwError> {
                (**self).read(now_ns)
            }

            fn write(&mut self, actuation: &Actuation, now_ns: u64) -> Result<(), HwError> {
                (**self).write(actuation, now_ns)
            }

            fn safe_stop(&mut self) {
                (**self).safe_stop();
            }

            fn backend_kind(&self) -> BackendKind {
                (**self).backend_kind()
            }
        }
    };
}

forward_hardware!(
    /// A boxed backend is a backend (a plant chosen at run time, `Box<dyn …>`, runs through
    /// the driver core like a concrete one; every call forwards, nothing allocates).
    Box<H>
);
forward_hardware!(
    /// A borrowed backend is a backend (the plant binary keeps ownership of its plant, to read
    /// its truth after the loop; every call forwards, nothing allocates).
    &mut H
);
