//! Suresh's circular task trajectory, 001 eq. (10) corrected per errata 001-1 (every constant
//! divided by 10, so that it lies in the 0.2..0.4 m reach): x = 0.05 + 0.033 sin t,
//! y = −0.35 − 0.033 cos t (m). Cartesian points are the same in frame A and frame B.

use super::CartesianRef;
use arm_model::Vec2;
use core::f64::consts::TAU;

/// x = cx + r sin(w t), y = cy − r cos(w t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SureshCircle {
    /// Centre (m).
    pub center: Vec2,
    /// Radius (m).
    pub radius: f64,
    /// w (rad/s).
    pub omega: f64,
}

impl SureshCircle {
    /// One revolution (s).
    pub fn duration_s(&self) -> f64 {
        TAU / self.omega
    }

    /// The reference at `t` (s).
    pub fn sample(&self, t: f64) -> CartesianRef {
        // 001 eq. (10), errata 001-1.
        let (s, c) = (self.omega * t).sin_cos();
        let (r, w) = (self.radius, self.omega);
        CartesianRef {
            p: Vec2::new(self.center[0] + r * s, self.center[1] - r * c),
            v: Vec2::new(r * w * c, r * w * s),
            a: Vec2::new(-r * w * w * s, r * w * w * c),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_below_the_centre_and_stays_in_the_suresh_reach() {
        let c = SureshCircle {
            center: Vec2::new(0.05, -0.35),
            radius: 0.033,
            omega: 1.0,
        };
        assert!((c.sample(0.0).p - Vec2::new(0.05, -0.383)).norm() < 1e-12);
        for i in 0..1000 {
            let r = c.sample(i as f64 * 0.01).p.norm();
            // SEEDS-SPEC §2.3: r in [0.3206, 0.3866] m against a reach of [0.2, 0.4] m.
            assert!((0.3205..=0.3867).contains(&r), "{r}");
        }
        let h = 1e-6;
        let d = (c.sample(1.0 + h).p - c.sample(1.0 - h).p) / (2.0 * h);
        assert!((d - c.sample(1.0).v).norm() < 1e-8);
    }
}
