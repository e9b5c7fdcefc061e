//! The controller's model of a dual-worm joint, 000 eqs. (4)-(8): the torque-transfer ratios
//! Delta of eqs. (6)-(7) (exponent sign corrected per erratum 000-1), the referred inertia
//! M_r, damping C_r and the torque matrix B, used with their sign (J_theta + M_r < 0 with the
//! Table 3 values, SEEDS-SPEC §1.1 / 000-16). The friction sign always comes from the mode
//! (erratum 000-13: sgn(0) = 0 would make the joint frictionless).

use scenarios::WormJointTable;

/// One joint's terms of eqs. (8) and (11) in one direction of motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointTerms {
    /// Delta_alpha (eq. (6)).
    pub delta_a: f64,
    /// Delta_beta (eq. (7)).
    pub delta_b: f64,
    /// J_theta + M_r,nn (kg m^2; negative with Table 3).
    pub j_eff: f64,
    /// C_nn + C_r,nn (N m s/rad).
    pub c_eff: f64,
    /// B_11 (B_23 for joint 2) = r_theta / (Delta_alpha r_alpha).
    pub b_a: f64,
    /// B_12 (B_24 for joint 2) = r_theta / (Delta_beta r_beta).
    pub b_b: f64,
}

/// A single worm's terms (the baseline joint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingleTerms {
    /// The worm's Delta.
    pub delta: f64,
    /// J_theta + referred worm inertia (kg m^2).
    pub j_eff: f64,
    /// C_theta + referred worm damping (N m s/rad).
    pub c_eff: f64,
    /// r_theta / (Delta r_worm).
    pub b: f64,
}

/// Table 3 as the controller uses it.
#[derive(Debug, Clone, PartialEq)]
pub struct WormJointModel {
    t: WormJointTable,
}

impl WormJointModel {
    /// The model of one Table 3 set.
    pub fn new(t: &WormJointTable) -> Self {
        Self { t: t.clone() }
    }

    /// The table.
    pub fn table(&self) -> &WormJointTable {
        &self.t
    }

    /// mu of worm `w` (0 alpha, 1 beta) at joint speed `rate` (rad/s).
    /// 000 eqs. (6)-(7), corrected per 000-1: mu_d + (mu_s - mu_d) exp(-|th'| / (eps sin g)).
    pub fn mu(&self, w: usize, rate: f64) -> f64 {
        let t = &self.t;
        let w = w.min(1);
        let (ms, md) = (t.mu_static[w], t.mu_dynamic[w]);
        md + (ms - md) * (-rate.abs() / (t.epsilon * t.lead_angle.sin())).exp()
    }

    /// (Delta_alpha, Delta_beta) at joint speed `rate` in the direction `sign` (+1 or -1).
    /// 000 eq. (6): Delta_a = (sin g + mu_a s cos g) / (cos g - mu_a s sin g);
    /// 000 eq. (7): Delta_b = (sin g - mu_b s cos g) / (cos g + mu_b s sin g).
    pub fn deltas(&self, rate: f64, sign: f64) -> (f64, f64) {
        let g = self.t.lead_angle;
        let (sg, cg) = g.sin_cos();
        let s = if sign < 0.0 { -1.0 } else { 1.0 };
        let (ma, mb) = (self.mu(0, rate), self.mu(1, rate));
        let da = (sg + ma * s * cg) / (cg - ma * s * sg);
        let db = (sg - mb * s * cg) / (cg + mb * s * sg);
        (da, db)
    }

    /// r_theta^2 / (r_w^2 tan g) of worm `w`.
    fn k(&self, w: usize) -> f64 {
        let t = &self.t;
        (t.r_theta / t.r_worm[w]).powi(2) / t.lead_angle.tan()
    }

    /// The dual-worm joint's terms. 000 eq. (8):
    /// M_r = J_a r_th^2/(Da r_a^2 tan g) + J_b r_th^2/(Db r_b^2 tan g), C_r likewise with
    /// C_fa, C_fb, B = [r_th/(Da r_a), r_th/(Db r_b)] (subscripts per erratum 000-6).
    pub fn dual_terms(&self, rate: f64, sign: f64) -> JointTerms {
        let t = &self.t;
        let (da, db) = self.deltas(rate, sign);
        let (ka, kb) = (self.k(0), self.k(1));
        JointTerms {
            delta_a: da,
            delta_b: db,
            j_eff: t.j_theta + t.j_worm[0] * ka / da + t.j_worm[1] * kb / db,
            c_eff: t.c_theta + t.c_worm[0] * ka / da + t.c_worm[1] * kb / db,
            b_a: t.r_theta / (da * t.r_worm[0]),
            b_b: t.r_theta / (db * t.r_worm[1]),
        }
    }

    /// The single-worm baseline's terms: one worm (Table 3's alpha values) that the user's
    /// push, which eq. (1) keeps in the direction of motion, presses onto its retreating
    /// flank, so it is always unwound: Delta = tan(g - phi) in both directions (eqs. (6)-(7)
    /// for a back-driven worm).
    pub fn single_terms(&self, rate: f64) -> SingleTerms {
        let t = &self.t;
        let g = t.lead_angle;
        let delta = (g - self.mu(0, rate).atan()).tan();
        let k = self.k(0);
        SingleTerms {
            delta,
            j_eff: t.j_theta + t.j_worm[0] * k / delta,
            c_eff: t.c_theta + t.c_worm[0] * k / delta,
            b: t.r_theta / (delta * t.r_worm[0]),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn table3() -> WormJointTable {
        WormJointTable {
            j_theta: 0.25122,
            c_theta: 0.005,
            r_theta: 0.025,
            j_worm: [0.003698, 0.003698],
            c_worm: [0.001, 0.001],
            r_worm: [0.0065, 0.0065],
            mu_static: [0.12, 0.16],
            mu_dynamic: [0.10, 0.14],
            epsilon: 0.001,
            lead_angle: 0.05236,
        }
    }

    #[test]
    fn the_referred_terms_match_seeds_spec_with_their_sign() {
        // SEEDS-SPEC §1.1, "Referred terms per joint".
        let m = WormJointModel::new(&table3());
        let fwd = m.dual_terms(0.1, 1.0);
        assert!((fwd.j_eff - -4.940).abs() < 2e-3, "{}", fwd.j_eff);
        assert!((fwd.c_eff - (0.005 - 1.404)).abs() < 2e-3, "{}", fwd.c_eff);
        assert!(
            (fwd.b_a - 25.10).abs() < 0.01 && (fwd.b_b - -44.23).abs() < 0.01,
            "{fwd:?}"
        );
        let back = m.dual_terms(0.1, -1.0);
        assert!((back.j_eff - -16.411).abs() < 5e-3, "{}", back.j_eff);
        assert!(
            (back.b_a - -81.24).abs() < 0.02 && (back.b_b - 19.84).abs() < 0.01,
            "{back:?}"
        );
        let rest = m.dual_terms(0.0, 1.0);
        assert!((rest.j_eff - -3.515).abs() < 2e-3, "{}", rest.j_eff);
        // Free motion is still damped: (C + C_r) / (J + M_r) > 0.
        for t in [fwd, back, rest] {
            assert!(t.c_eff / t.j_eff > 0.0);
        }
    }

    #[test]
    fn the_sign_comes_from_the_mode_never_from_a_zero_speed() {
        let m = WormJointModel::new(&table3());
        let (da, db) = m.deltas(0.0, 1.0);
        assert!(
            (da - 0.17350).abs() < 1e-4 && (db - -0.10670).abs() < 1e-4,
            "{da} {db}"
        );
        let (da, db) = m.deltas(0.0, -1.0);
        assert!(
            (da - -0.06717).abs() < 1e-4 && (db - 0.21420).abs() < 1e-4,
            "{da} {db}"
        );
    }

    #[test]
    fn a_single_unwound_worm_has_a_negative_ratio() {
        let m = WormJointModel::new(&table3());
        let s = m.single_terms(0.1);
        assert!((s.delta - -0.04734).abs() < 1e-4, "{}", s.delta);
        assert!(s.j_eff < 0.0 && s.b < 0.0 && s.c_eff / s.j_eff > 0.0);
    }
}
