//! The link compliance between a joint's worm wheel (where the encoder sits) and the link
//! (where the strain gauges and the handle are): a torsional spring-damper whose torque is
//! the link torque tau_act the gauges measure (000 eq. (9)).

/// A torsional spring-damper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkSpring {
    /// Stiffness (N m/rad).
    pub stiffness: f64,
    /// Damping (N m s/rad).
    pub damping: f64,
}

impl LinkSpring {
    /// The torque the link applies to the wheel, `k (q - theta) + c (q' - theta')`: positive
    /// when the link is pushed ahead of the wheel (a user pushing toward +q), the sign of
    /// tau_act in 000 eq. (9).
    pub fn torque(&self, theta: f64, theta_rate: f64, q: f64, q_rate: f64) -> f64 {
        self.stiffness * (q - theta) + self.damping * (q_rate - theta_rate)
    }

    /// The same damping ratio on a stiffer spring (the "rigid" stand-in).
    pub fn stiffened(&self, stiffness: f64) -> Self {
        Self {
            stiffness,
            damping: self.damping * (stiffness / self.stiffness).sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_link_pushed_ahead_pulls_the_wheel_forward() {
        let s = LinkSpring {
            stiffness: 3000.0,
            damping: 10.0,
        };
        assert!((s.torque(0.0, 0.0, 1e-3, 0.0) - 3.0).abs() < 1e-12);
        assert!(s.torque(1e-3, 0.0, 0.0, 0.0) < 0.0);
        let r = s.stiffened(3.0e5);
        assert!((r.damping - 100.0).abs() < 1e-9);
    }
}
