//! Suresh's joint disturbance, 001 eq. (7) (errata 001-10): tau_d,n = k_n(t) sign(q_n'),
//! k_n(t) = A_n sin(omega t + phase). Amplitude and frequency are not reported: the scenario
//! sets them (ASSUMPTION). It acts in the plant only; t runs from the first applied command.

use crate::friction::smooth_sign;
use arm_model::Vec2;
use scenarios::DisturbanceConfig;

/// The disturbance torque model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbance {
    amplitude: Vec2,
    omega: f64,
    phase: f64,
    eps: f64,
}

impl Disturbance {
    /// From the scenario's `[plant.disturbance]`.
    pub fn from_config(d: &DisturbanceConfig) -> Self {
        Self {
            amplitude: Vec2::new(d.amplitude[0], d.amplitude[1]),
            omega: d.omega_rad_s,
            phase: d.phase_rad,
            eps: d.sign_smoothing_rad_s,
        }
    }

    /// tau_d at motion time `t` (s) and joint rates `dq` (N m), added to the load like
    /// 001 eq. (1): M q'' + N + tau_d = tau.
    pub fn torque(&self, t: f64, dq: Vec2) -> Vec2 {
        let k = (self.omega * t + self.phase).sin();
        Vec2::new(
            self.amplitude[0] * k * smooth_sign(dq[0], self.eps),
            self.amplitude[1] * k * smooth_sign(dq[1], self.eps),
        )
    }
}
