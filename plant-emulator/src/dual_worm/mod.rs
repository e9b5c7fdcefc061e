//! The emulated rig of paper 000 (Reedman & Bouazza-Marouf): the actively constrained
//! dual-worm arm as physics from which the paper's behaviour emerges (self-locking, backlash
//! cancelled by two worms, link compliance), its sensors, the virtual operator at the handle,
//! the single-worm baseline, and the plant-truth counters of motion against or without the
//! user. Eqs. (4)-(21) are the controller's model (controller/src/laws/reedman/), not used
//! here, so model mismatch is real.

pub mod arm;
pub mod compliance;
pub mod friction;
pub mod hardware;
pub mod joint;
pub mod mesh;
pub mod motor;
pub mod operator;
pub mod sensors;
pub mod truth;

pub use arm::{ArmTruth, DriveKind, DualWormArm};
pub use hardware::{DualWormEmulator, RigSpec};
pub use operator::{HandleState, PathView, VirtualOperator};
pub use truth::{MotionTruth, TruthRecorder, MOTION_EPS_RAD};

#[cfg(test)]
mod physics_tests;
