//! The Micro-Box workspace reference, 002 eq. (4.1): an ellipse (errata 002-6), run twice
//! forward and twice back by the phase phi(t) = 2 pi (1 − cos t), after a hold.

use super::CartesianRef;
use arm_model::Vec2;
use core::f64::consts::{PI, TAU};

/// x = cx + ax cos phi, y = cy + ay sin phi, phi = 2 pi (1 − cos t'), t' = max(t − hold, 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MicroboxEllipse {
    /// Centre (m): (0.18, 0.06) in the paper.
    pub center: Vec2,
    /// Semi-axes (m): (0.044, 0.06) in the paper.
    pub semi_axes: Vec2,
    /// Hold at the start point (s): 1 s in the paper (SEEDS-SPEC §3.3).
    pub hold_s: f64,
}

impl MicroboxEllipse {
    /// Hold plus one whole period of t' in [0, 2 pi].
    pub fn duration_s(&self) -> f64 {
        self.hold_s + TAU
    }

    /// The reference at time `t` (s). Before the hold ends and after the period it rests.
    pub fn sample(&self, t: f64) -> CartesianRef {
        // SEEDS-SPEC §3.3: t_traj = max(t − 1, 0); clamp at the end so the arm rests at the start point.
        let tt = (t - self.hold_s).clamp(0.0, TAU);
        let moving = t > self.hold_s && t - self.hold_s < TAU;
        // 002 eq. (4.1): phi = 2 pi (1 − cos t), phi' = 2 pi sin t, phi'' = 2 pi cos t.
        let phi = 2.0 * PI * (1.0 - tt.cos());
        let (dphi, ddphi) = if moving {
            (2.0 * PI * tt.sin(), 2.0 * PI * tt.cos())
        } else {
            (0.0, 0.0)
        };
        let (s, c) = phi.sin_cos();
        let (ax, ay) = (self.semi_axes[0], self.semi_axes[1]);
        CartesianRef {
            p: Vec2::new(self.center[0] + ax * c, self.center[1] + ay * s),
            v: Vec2::new(-ax * s * dphi, ay * c * dphi),
            a: Vec2::new(
                -ax * (c * dphi * dphi + s * ddphi),
                ay * (-s * dphi * dphi + c * ddphi),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> MicroboxEllipse {
        MicroboxEllipse {
            center: Vec2::new(0.18, 0.06),
            semi_axes: Vec2::new(0.044, 0.06),
            hold_s: 1.0,
        }
    }

    #[test]
    fn starts_and_ends_at_rest_at_the_papers_start_point() {
        let e = paper();
        for t in [0.0, 0.5, 1.0, e.duration_s(), e.duration_s() + 1.0] {
            let r = e.sample(t);
            assert!(
                (r.p - Vec2::new(0.224, 0.06)).norm() < 1e-12,
                "t={t}: {:?}",
                r.p
            );
            assert!(r.v.norm() < 1e-12);
        }
    }

    #[test]
    fn velocity_and_acceleration_are_the_derivatives_of_position() {
        let e = paper();
        let h = 1e-6;
        for i in 1..60 {
            let t = 1.0 + i as f64 * 0.1;
            let (rm, r, rp) = (e.sample(t - h), e.sample(t), e.sample(t + h));
            assert!(((rp.p - rm.p) / (2.0 * h) - r.v).norm() < 1e-6, "t={t}");
            assert!(((rp.v - rm.v) / (2.0 * h) - r.a).norm() < 1e-4, "t={t}");
        }
    }

    #[test]
    fn peak_speed_is_the_specs_0_377_m_per_s() {
        let e = paper();
        let peak = (0..62_832)
            .map(|i| e.sample(1.0 + i as f64 * 1e-4).v.norm())
            .fold(0.0, f64::max);
        assert!((peak - 0.377).abs() < 0.001, "{peak}");
    }
}
