//! Rigid-body dynamics of the 2R arm in frame A (SEEDS-SPEC §0.2, general links):
//! M(q) q'' + C(q,q') q' + G(q) + D q' = tau, energies and the Cartesian mass matrix.

use crate::{Arm, Mat2, Vec2};

/// [`Arm::cartesian_mass_matrix`] returns `None` when |sin q2| is below this: the Jacobian
/// (det J = l1 l2 sin q2, SEEDS-SPEC §0.3) is then too close to singular for J^-1 to mean
/// anything (M_x grows like 1/sin^2 q2).
pub const SINGULAR_SIN_Q2: f64 = 1e-6;

impl Arm {
    /// Joint-space mass matrix, symmetric positive definite. SEEDS-SPEC §0.2:
    /// M11 = Ic1 + Ic2 + m1 a1^2 + m2 (l1^2 + a2^2 + 2 l1 a2 cos q2),
    /// M12 = M21 = Ic2 + m2 (a2^2 + l1 a2 cos q2), M22 = Ic2 + m2 a2^2.
    pub fn mass_matrix(&self, q: Vec2) -> Mat2 {
        let kc = self.k_c * q[1].cos();
        let m12 = self.k_b + kc;
        Mat2::new(self.k_a + 2.0 * kc, m12, m12, self.k_b)
    }

    /// Coriolis and centrifugal torques, the vector C(q,q') q'. SEEDS-SPEC §0.2 with
    /// h = m2 l1 a2 sin q2: C q' = [-h (2 q1' q2' + q2'^2), h q1'^2]
    /// (also 000 eq. (3) V_m q', 002 eq. (4.5)).
    pub fn coriolis(&self, q: Vec2, dq: Vec2) -> Vec2 {
        let h = self.k_c * q[1].sin();
        Vec2::new(
            -h * (2.0 * dq[0] * dq[1] + dq[1] * dq[1]),
            h * dq[0] * dq[0],
        )
    }

    /// Gravity torques G(q), frame A, g along -y. SEEDS-SPEC §0.2:
    /// G1 = g (m1 a1 + m2 l1) cos q1 + m2 g a2 cos(q1+q2), G2 = m2 g a2 cos(q1+q2).
    pub fn gravity(&self, q: Vec2) -> Vec2 {
        let c1 = q[0].cos();
        let c12 = (q[0] + q[1]).cos();
        Vec2::new(self.g_1 * c1 + self.g_2 * c12, self.g_2 * c12)
    }

    /// Joint viscous damping torques diag(b1, b2) q' (000 eq. (3) C = diag(C11, C22);
    /// 001 eq. (4) b_n, counted once per SEEDS-SPEC §2.1).
    pub fn damping(&self, dq: Vec2) -> Vec2 {
        Vec2::new(self.b1 * dq[0], self.b2 * dq[1])
    }

    /// Joint accelerations q'' = M^-1 (tau - C q' - G - D q') (SEEDS-SPEC §0.2),
    /// solved in closed form (Cramer's rule on the 2x2 M).
    pub fn forward_dynamics(&self, q: Vec2, dq: Vec2, tau: Vec2) -> Vec2 {
        let rhs = tau - self.coriolis(q, dq) - self.gravity(q) - self.damping(dq);
        let m = self.mass_matrix(q);
        let (m11, m12, m22) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
        let det = m11 * m22 - m12 * m12;
        Vec2::new(
            (m22 * rhs[0] - m12 * rhs[1]) / det,
            (m11 * rhs[1] - m12 * rhs[0]) / det,
        )
    }

    /// Joint torques for a motion: tau = M q'' + C q' + G + D q' (SEEDS-SPEC §0.2).
    pub fn inverse_dynamics(&self, q: Vec2, dq: Vec2, ddq: Vec2) -> Vec2 {
        self.mass_matrix(q) * ddq + self.coriolis(q, dq) + self.gravity(q) + self.damping(dq)
    }

    /// Kinetic energy (1/2) q'^T M(q) q', J.
    pub fn kinetic_energy(&self, q: Vec2, dq: Vec2) -> f64 {
        0.5 * dq.dot(&(self.mass_matrix(q) * dq))
    }

    /// Potential energy, J, zero when both centres of mass are at y = 0:
    /// V = g (m1 a1 + m2 l1) sin q1 + g m2 a2 sin(q1+q2), whose gradient is G (SEEDS-SPEC §0.2).
    pub fn potential_energy(&self, q: Vec2) -> f64 {
        self.g_1 * q[0].sin() + self.g_2 * (q[0] + q[1]).sin()
    }

    /// Cartesian (operational-space) mass matrix M_x = J^-T M J^-1, kg (002 eq. (4.9)).
    /// `None` when |sin q2| < [`SINGULAR_SIN_Q2`] (stretched or folded arm).
    pub fn cartesian_mass_matrix(&self, q: Vec2) -> Option<Mat2> {
        if q[1].sin().abs() < SINGULAR_SIN_Q2 {
            return None;
        }
        let j = self.jacobian(q);
        let det = j[(0, 0)] * j[(1, 1)] - j[(0, 1)] * j[(1, 0)];
        let j_inv = Mat2::new(j[(1, 1)], -j[(0, 1)], -j[(1, 0)], j[(0, 0)]) / det;
        let mx = j_inv.transpose() * self.mass_matrix(q) * j_inv;
        // Symmetric in exact arithmetic; remove the rounding asymmetry.
        Some((mx + mx.transpose()) * 0.5)
    }
}
