//! The speed demand from the user's force, 000 eq. (2) (third branch restored per erratum
//! 000-7): a C1 cubic from 0 at F_u,min to V_d,max at F_u,max.

/// Eq. (2)'s constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityLaw {
    /// F_u,min (N).
    pub f_min: f64,
    /// F_u,max (N).
    pub f_max: f64,
    /// V_d,max (m/s).
    pub v_max: f64,
}

impl VelocityLaw {
    /// |V_d| for a user force of magnitude `f` (N). 000 eq. (2):
    /// 0 below F_u,min; V_d,max (3 xi^2 - 2 xi^3), xi = (|F_u| - F_u,min)/(F_u,max - F_u,min);
    /// V_d,max above F_u,max (erratum 000-7).
    pub fn speed(&self, f: f64) -> f64 {
        if f.is_nan() || f < self.f_min {
            return 0.0;
        }
        if f > self.f_max {
            return self.v_max;
        }
        let xi = (f - self.f_min) / (self.f_max - self.f_min);
        self.v_max * xi * xi * (3.0 - 2.0 * xi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: VelocityLaw = VelocityLaw {
        f_min: 5.0,
        f_max: 15.0,
        v_max: 0.01,
    };

    #[test]
    fn the_cubic_joins_its_ends_with_zero_slope() {
        assert_eq!(L.speed(4.99), 0.0);
        assert_eq!(L.speed(5.0), 0.0);
        assert!((L.speed(10.0) - 0.005).abs() < 1e-15);
        assert!((L.speed(15.0) - 0.01).abs() < 1e-15);
        assert_eq!(L.speed(50.0), 0.01);
        assert_eq!(L.speed(f64::NAN), 0.0);
        let h = 1e-6;
        assert!((L.speed(5.0 + h) - L.speed(5.0)) / h < 1e-7);
        assert!((L.speed(15.0) - L.speed(15.0 - h)) / h < 1e-7);
    }
}
