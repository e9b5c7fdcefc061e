//! Thread friction of one worm mesh: the stick-slip coefficient of 000 eqs. (6)-(7) (exponent
//! sign corrected per erratum 000-1) and the friction-cone bounds on the worm's load torque
//! that the Karnopp stiction treatment of [`super::joint`] needs.

/// Friction between one worm's thread and the wheel teeth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThreadFriction {
    mu_s: f64,
    mu_d: f64,
    /// eps sin(gamma): the joint speed that sets the Stribeck decay (rad/s).
    stribeck_rate: f64,
    gamma: f64,
    r_worm: f64,
}

impl ThreadFriction {
    /// Friction of a worm of contact radius `r_worm` (m) and lead angle `gamma` (rad), with
    /// static / dynamic coefficients `mu_s`, `mu_d` and the friction constant `eps` (rad/s).
    pub fn new(mu_s: f64, mu_d: f64, eps: f64, gamma: f64, r_worm: f64) -> Self {
        Self {
            mu_s,
            mu_d,
            stribeck_rate: eps * gamma.sin(),
            gamma,
            r_worm,
        }
    }

    /// The friction coefficient at joint speed `wheel_rate` (rad/s).
    /// 000 eqs. (6)-(7), corrected per 000-1: mu = mu_d + (mu_s - mu_d) exp(-|th'| / (eps sin g)).
    pub fn mu(&self, wheel_rate: f64) -> f64 {
        self.mu_d + (self.mu_s - self.mu_d) * (-wheel_rate.abs() / self.stribeck_rate).exp()
    }

    /// The torque the mesh loads the worm with (opposing its motor) while the thread slides,
    /// for the signed axial force `f_ax` the worm exerts on the wheel (N, + pushes the wheel
    /// toward +theta) and the worm's speed `omega` (rad/s, + advances the contact toward +theta):
    /// `r_w F tan(g + atan(mu) sgn(omega F))`. With a driving worm (omega F > 0) this is the
    /// `tan(g + phi)` of eq. (6); a back-driven worm gets `tan(g - phi) < 0` (self-locking: the
    /// mesh then holds the worm back), the closed form of eqs. (6)-(7) (SEEDS-SPEC §1.1).
    pub fn sliding_load(&self, f_ax: f64, omega: f64, wheel_rate: f64) -> f64 {
        if f_ax == 0.0 {
            return 0.0;
        }
        let s = (omega * f_ax).signum();
        let phi = self.mu(wheel_rate).atan();
        self.r_worm * f_ax * (self.gamma + s * phi).tan()
    }

    /// The range of load torques static friction can supply while the worm stands still under
    /// axial force `f_ax`: any thread-force angle inside the friction cone, `r_w F tan(g ± phi_s)`,
    /// returned as (lowest, highest). Since mu_s > tan(g) the range contains 0: an unpowered
    /// worm holds any wheel load (000 Sec. 2.1).
    pub fn stick_range(&self, f_ax: f64) -> (f64, f64) {
        let phi = self.mu_s.atan();
        let a = self.r_worm * f_ax * (self.gamma - phi).tan();
        let b = self.r_worm * f_ax * (self.gamma + phi).tan();
        (a.min(b), a.max(b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 0.05236;

    fn alpha() -> ThreadFriction {
        ThreadFriction::new(0.12, 0.10, 0.001, G, 0.0065)
    }
    fn beta() -> ThreadFriction {
        ThreadFriction::new(0.16, 0.14, 0.001, G, 0.0065)
    }

    #[test]
    fn mu_goes_from_static_at_rest_to_dynamic_in_motion() {
        let f = alpha();
        assert!((f.mu(0.0) - 0.12).abs() < 1e-12);
        assert!((f.mu(0.01) - 0.10).abs() < 1e-12);
        assert!(f.mu(5e-5) < 0.12 && f.mu(5e-5) > 0.10);
    }

    #[test]
    fn sliding_ratios_match_the_transfer_ratio_table() {
        // SEEDS-SPEC §1.1: Delta_alpha(th' >> 0) = +0.15321, Delta_beta(th' >> 0) = -0.08695,
        // Delta_alpha(th' << 0) = -0.04734, Delta_beta(th' << 0) = +0.19383. Here as load / (r_w F).
        let (a, b) = (alpha(), beta());
        let r = 0.0065;
        // alpha pushes + (F > 0) while advancing (omega > 0): driving.
        assert!((a.sliding_load(100.0, 1.0, 0.1) / (r * 100.0) - 0.15321).abs() < 1e-4);
        // beta pushes - (F < 0) while the wheel advances (omega > 0): back-driven, self-locking.
        assert!((b.sliding_load(-100.0, 1.0, 0.1) / (r * -100.0) - -0.08695).abs() < 1e-4);
        // alpha pushed back (omega < 0, F > 0): back-driven.
        assert!((a.sliding_load(100.0, -1.0, -0.1) / (r * 100.0) - -0.04734).abs() < 1e-4);
        // beta drives toward - (omega < 0, F < 0).
        assert!((b.sliding_load(-100.0, -1.0, -0.1) / (r * -100.0) - 0.19383).abs() < 1e-4);
    }

    #[test]
    fn a_still_worm_holds_any_wheel_load_unpowered() {
        for f in [alpha(), beta()] {
            for load in [-5000.0, -10.0, 10.0, 5000.0] {
                let (lo, hi) = f.stick_range(load);
                assert!(lo < 0.0 && hi > 0.0, "{load}: ({lo}, {hi})");
            }
        }
    }
}
