//! Suresh's joint disturbance, 001 eq. (7) (errata 001-10): tau_d,n = k_n(t) sign(q_n'),
//! k_n(t) = A_n sin(omega t + phase), with sign(q') smoothed as tanh(q' / eps). One model for
//! the plant that feels it and the law that may cancel it (the printed eq. (13)), so both
//! evaluate the very same arithmetic.

use crate::Vec2;

/// sign(v) as tanh(v / eps) so a fixed-step integrator sees a continuous right-hand side;
/// the hard sign for eps = 0 (0 at v = 0).
pub fn smooth_sign(v: f64, eps: f64) -> f64 {
    if eps > 0.0 {
        (v / eps).tanh()
    } else if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The disturbance torque model of 001 eq. (7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbance {
    amplitude: Vec2,
    omega: f64,
    phase: f64,
    eps: f64,
}

impl Disturbance {
    /// A_n = `amplitude` (N m), omega (rad/s), phase (rad), sign smoothing `eps` (rad/s).
    pub fn new(amplitude: Vec2, omega: f64, phase: f64, eps: f64) -> Self {
        Self {
            amplitude,
            omega,
            phase,
            eps,
        }
    }

    /// tau_d at time `t` (s) and joint rates `dq` (N m), added to the load like
    /// 001 eq. (1): M q'' + N + tau_d = tau.
    pub fn torque(&self, t: f64, dq: Vec2) -> Vec2 {
        let k = (self.omega * t + self.phase).sin();
        Vec2::new(
            self.amplitude[0] * k * smooth_sign(dq[0], self.eps),
            self.amplitude[1] * k * smooth_sign(dq[1], self.eps),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sign_is_smooth_or_hard_as_asked() {
        assert_eq!(smooth_sign(-2.0, 0.0), -1.0);
        assert_eq!(smooth_sign(0.0, 0.0), 0.0);
        assert!((smooth_sign(1e-3, 1e-3) - 1f64.tanh()).abs() < 1e-15);
    }

    #[test]
    fn the_torque_follows_the_motion_sign_and_the_sine() {
        let d = Disturbance::new(Vec2::new(2.0, 1.0), 1.0, 0.0, 0.0);
        let t = d.torque(core::f64::consts::FRAC_PI_2, Vec2::new(1.0, -1.0));
        assert!(
            (t[0] - 2.0).abs() < 1e-12 && (t[1] + 1.0).abs() < 1e-12,
            "{t}"
        );
    }
}
