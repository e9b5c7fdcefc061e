//! `Arm`: an arm parameter set turned into the constants that kinematics and dynamics use.

use crate::error::ParamError;
use crate::params::{ArmParams, Link};

/// A 2R planar arm in frame A (SEEDS-SPEC §0.1). Build it once from validated parameters;
/// every method is allocation-free (fixed-size nalgebra types only).
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    params: ArmParams,
    /// Link lengths l1, l2 (m).
    pub(crate) l1: f64,
    pub(crate) l2: f64,
    /// Mass-matrix constants (SEEDS-SPEC §0.2):
    /// M11 = k_a + 2 k_c cos q2, M12 = k_b + k_c cos q2, M22 = k_b, with
    /// k_a = Ic1 + Ic2 + m1 a1^2 + m2 (l1^2 + a2^2), k_b = Ic2 + m2 a2^2, k_c = m2 l1 a2.
    /// k_c is also the h / sin q2 of the Coriolis vector.
    pub(crate) k_a: f64,
    pub(crate) k_b: f64,
    pub(crate) k_c: f64,
    /// Gravity constants, frame A (SEEDS-SPEC §0.2):
    /// G1 = g_1 cos q1 + g_2 cos(q1+q2), G2 = g_2 cos(q1+q2),
    /// g_1 = g (m1 a1 + m2 l1), g_2 = g m2 a2.
    pub(crate) g_1: f64,
    pub(crate) g_2: f64,
    /// Joint viscous damping b1, b2 (N m s/rad).
    pub(crate) b1: f64,
    pub(crate) b2: f64,
}

/// Stand-in for a missing link in unvalidated parameters: it makes the model degenerate
/// (NaN results) instead of panicking.
const NO_LINK: Link = Link {
    length: 0.0,
    mass: 0.0,
    com: 0.0,
    inertia: 0.0,
    damping: 0.0,
};

impl Arm {
    /// Precompute the arm's constants. `params` should have passed
    /// [`ArmParams::validate`] (as everything from [`ArmParams::load`] has); use
    /// [`Arm::try_new`] for parameters built in code. Invalid parameters do not panic
    /// but give meaningless (often NaN) results.
    pub fn new(params: &ArmParams) -> Arm {
        let p1 = params.link.first().unwrap_or(&NO_LINK);
        let p2 = params.link.get(1).unwrap_or(&NO_LINK);
        let (l1, m1, a1, ic1) = (p1.length, p1.mass, p1.com, p1.inertia);
        let (l2, m2, a2, ic2) = (p2.length, p2.mass, p2.com, p2.inertia);
        let g = params.gravity;
        Arm {
            params: params.clone(),
            l1,
            l2,
            // SEEDS-SPEC §0.2, general links (a_n = com, Ic_n = inertia about the COM)
            k_a: ic1 + ic2 + m1 * a1 * a1 + m2 * (l1 * l1 + a2 * a2),
            k_b: ic2 + m2 * a2 * a2,
            k_c: m2 * l1 * a2,
            g_1: g * (m1 * a1 + m2 * l1),
            g_2: g * m2 * a2,
            b1: p1.damping,
            b2: p2.damping,
        }
    }

    /// Validate `params` (messages start with "<in-memory>") and build the arm.
    pub fn try_new(params: &ArmParams) -> Result<Arm, ParamError> {
        params.validate("<in-memory>")?;
        Ok(Arm::new(params))
    }

    /// The parameters this arm was built from.
    pub fn params(&self) -> &ArmParams {
        &self.params
    }
}
