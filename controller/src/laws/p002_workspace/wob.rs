//! The workspace observer (WOB) of 002 eqs. (4.18)-(4.21), per Cartesian axis, discretized
//! with a zero-order hold at the control period as SEEDS-SPEC §3.2 writes it:
//!   z_k = z_{k−1} + (1 − e^{−g Ts}) (u_{k−1} − z_{k−1}),  F_dis_hat_k = z_k − g M_nom x'_k,
//!   u_k = F_ref,k + g M_nom x'_k,
//! i.e. F_dis_hat = g/(s+g) (F_ref − M_nom s x') (002 eq. (4.20), corrected per 002-7: the
//! filter input is the total force command F_ref). The estimate at step k uses this step's
//! velocity; the filter has seen the inputs up to step k−1. M_nom is the scalar M_n of
//! Table 2 or M_x(q) (errata 002-17).

use arm_model::{Mat2, Vec2};
use super::config::WobNominal;

/// The observer's state.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceObserver {
    /// g_wob (rad/s).
    pub g: f64,
    /// M_n (kg), used with [`WobNominal::ScalarMass`].
    pub nominal_mass: f64,
    /// Which nominal inertia.
    pub nominal: WobNominal,
    z: Vec2,
    u_prev: Vec2,
    estimate: Vec2,
}

impl WorkspaceObserver {
    /// A fresh observer (no disturbance estimated yet).
    pub fn new(g: f64, nominal_mass: f64, nominal: WobNominal) -> Self {
        Self {
            g,
            nominal_mass,
            nominal,
            z: Vec2::zeros(),
            u_prev: Vec2::zeros(),
            estimate: Vec2::zeros(),
        }
    }

    /// The latest estimate F_dis_hat (N).
    pub fn estimate(&self) -> Vec2 {
        self.estimate
    }

    fn momentum(&self, xdot: Vec2, mx: &Mat2) -> Vec2 {
        match self.nominal {
            WobNominal::ScalarMass => self.nominal_mass * xdot,
            WobNominal::CartesianMass => mx * xdot,
        }
    }

    /// Step k: advances the filter over the last period `dt` (s) and returns F_dis_hat_k for
    /// the tip velocity `xdot` (m/s) and Cartesian mass matrix `mx` measured now.
    pub fn observe(&mut self, xdot: Vec2, mx: &Mat2, dt: f64) -> Vec2 {
        // 002 eq. (4.20), corrected per 002-7, exact ZOH discretization of g/(s+g).
        let alpha = 1.0 - (-self.g * dt).exp();
        self.z += alpha * (self.u_prev - self.z);
        self.estimate = self.z - self.g * self.momentum(xdot, mx);
        self.estimate
    }

    /// Records the total force command `f_ref` (N) issued at this step (the filter's next input).
    pub fn commit(&mut self, f_ref: Vec2, xdot: Vec2, mx: &Mat2) {
        self.u_prev = f_ref + self.g * self.momentum(xdot, mx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_disturbance_on_the_nominal_mass_is_estimated() {
        // Nominal plant M_n x'' = F_ref − F_dis (002 eq. (4.18)) with F_dis = (0.3, −0.2) N.
        let (mn, dt) = (0.1, 1e-3);
        let f_dis = Vec2::new(0.3, -0.2);
        let mut wob = WorkspaceObserver::new(20.0, mn, WobNominal::ScalarMass);
        let mut v = Vec2::zeros();
        for k in 0..2000 {
            let f_ref = Vec2::new((k as f64 * 0.01).sin(), 0.5);
            wob.observe(v, &Mat2::identity(), dt);
            wob.commit(f_ref, v, &Mat2::identity());
            v += (f_ref - f_dis) / mn * dt;
        }
        assert!(
            (wob.estimate() - f_dis).norm() < 1e-2,
            "{:?}",
            wob.estimate()
        );
    }
}
