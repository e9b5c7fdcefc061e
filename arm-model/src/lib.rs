//! arm-model: kinematics, rigid-body dynamics, integration and parameter files of the
//! 2-DOF planar (2R) arm, all in one angle convention, frame A (SEEDS-SPEC §0.1):
//! q1 measured from +x, counter-clockwise positive, q2 relative to link 1, gravity along -y.
//! SI units throughout (m, kg, kg m^2, rad, N m).
//!
//! Build an [`Arm`] once from validated [`ArmParams`] (usually read from a preset in
//! `scenarios/arms/*.toml`); every method of [`Arm`] is allocation-free and can be called
//! on the real-time path.
//!
//! ```
//! use arm_model::{Arm, ArmParams, Elbow, Vec2};
//! let text = r#"
//! name = "demo"
//! gravity = 0.0
//! [[link]]
//! length = 0.12
//! mass = 0.1
//! com = 0.12
//! inertia = 0.0
//! damping = 0.005
//! [[link]]
//! length = 0.12
//! mass = 0.1
//! com = 0.12
//! inertia = 0.0
//! damping = 0.005
//! "#;
//! let params = ArmParams::from_toml_str(text, "demo.toml")?;
//! let arm = Arm::new(&params);
//! let q = arm.inverse(Vec2::new(0.1, 0.2), Elbow::Positive)?;
//! assert!((arm.forward(q) - Vec2::new(0.1, 0.2)).norm() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod arm;
mod disturbance;
mod dynamics;
mod error;
mod frames;
mod integrate;
mod kinematics;
mod params;
mod toml_read;
mod validate;

pub use arm::Arm;
pub use disturbance::{smooth_sign, Disturbance};
pub use dynamics::SINGULAR_SIN_Q2;
pub use error::{IkError, ParamError};
pub use frames::{frame_a_to_b, frame_b_to_a};
pub use integrate::ArmState;
pub use kinematics::Elbow;
pub use params::{ArmParams, Link};

/// A 2-vector of f64 (joint angles, rates, torques, or a Cartesian point in the arm's plane).
pub type Vec2 = nalgebra::Vector2<f64>;
/// A 2x2 matrix of f64 (mass matrix, Jacobian).
pub type Mat2 = nalgebra::Matrix2<f64>;
