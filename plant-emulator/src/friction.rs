//! Joint friction of the emulated plants: viscous plus Coulomb, the Coulomb sign smoothed as
//! tanh(q' / eps) so the fixed-step integrator sees a continuous right-hand side.

use crate::rigid_plant::FrictionConfig;
use arm_model::Vec2;

/// tau_f = V q' + F_c tanh(q' / eps), per joint (N m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointFriction {
    viscous: Vec2,
    coulomb: Vec2,
    eps: f64,
}

pub use arm_model::smooth_sign;

impl JointFriction {
    /// From the scenario's `[plant.friction]`.
    pub fn from_config(f: &FrictionConfig) -> Self {
        Self {
            viscous: Vec2::new(f.viscous[0], f.viscous[1]),
            coulomb: Vec2::new(f.coulomb[0], f.coulomb[1]),
            eps: f.coulomb_smoothing_rad_s,
        }
    }

    /// The friction torque opposing the joint rates `dq` (N m).
    pub fn torque(&self, dq: Vec2) -> Vec2 {
        Vec2::new(
            self.viscous[0] * dq[0] + self.coulomb[0] * smooth_sign(dq[0], self.eps),
            self.viscous[1] * dq[1] + self.coulomb[1] * smooth_sign(dq[1], self.eps),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_opposes_motion_and_saturates_at_the_coulomb_level() {
        let f = JointFriction::from_config(&FrictionConfig {
            viscous: [0.01, 0.0],
            coulomb: [0.02, 0.03],
            coulomb_smoothing_rad_s: 1e-2,
        });
        let t = f.torque(Vec2::new(1.0, -1.0));
        assert!(
            (t[0] - 0.03).abs() < 1e-9 && (t[1] + 0.03).abs() < 1e-9,
            "{t:?}"
        );
        assert_eq!(f.torque(Vec2::zeros()), Vec2::zeros());
    }
}
