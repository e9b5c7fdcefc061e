//! The settings tables of paper 002's laws (`[law]` for `method1`, `method2`, `method3`) and
//! their validation; every message names the file and the `law.` field.

use arm_model::Elbow;
use scenarios::checks::{all_non_negative, all_positive, positive};
use scenarios::ScenarioError;
use serde::{Deserialize, Serialize};

fn default_elbow() -> Elbow {
    Elbow::Positive
}

/// `[law]` of `law = "method1"`: 002 eqs. (3.1)-(3.4) and Method 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Method1Config {
    /// K_p (1/s^2).
    pub kp: f64,
    /// K_d (1/s).
    pub kd: f64,
    /// IK branch.
    #[serde(default = "default_elbow")]
    pub elbow: Elbow,
    /// Independent joints (the paper's Method 1 puts no M, V in the law): tau_n = J_n u_n with
    /// these constant nominal joint inertias (kg m^2). Absent: tau = M(q) u + C q' + G.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_inertia: Option<[f64; 2]>,
}

/// Which form of the Direct Cartesian law (002 Method 2) to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CartesianForm {
    /// As printed (errata 002-4, 002-5): F_ref = M_x a, tau = J^T F_ref.
    #[default]
    Printed,
    /// The exact operational-space law: tau = J^T M_x (a − J' q') + C(q, q') q'.
    Exact,
}

/// `[law]` of `law = "method2"`: 002 eqs. (4.6)-(4.10), (4.14)-(4.17).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Method2Config {
    /// K_px = K_py (1/s^2).
    pub kp: f64,
    /// K_dx = K_dy (1/s).
    pub kd: f64,
    /// Printed or exact law.
    #[serde(default)]
    pub form: CartesianForm,
    /// Reflected rotor inertia N^2 J_m (kg m^2) per joint, added to the diagonal of the
    /// nominal M(q) from which M_x is formed (0: the arm file's links only).
    #[serde(default)]
    pub rotor_inertia: [f64; 2],
}

/// The nominal inertia of the workspace observer (SEEDS-SPEC §3.2, errata 002-7, 002-17).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WobNominal {
    /// The literal scalar nominal mass M_n of Table 2 on each axis.
    #[default]
    ScalarMass,
    /// The configuration-dependent Cartesian mass matrix M_x(q).
    CartesianMass,
}

/// `[law]` of `law = "method3"`: Direct Cartesian + workspace observer, 002 eqs. (4.18)-(4.21).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Method3Config {
    /// K_p (1/s^2).
    pub kp: f64,
    /// K_d (1/s).
    pub kd: f64,
    /// The Direct Cartesian core: printed or exact.
    #[serde(default)]
    pub form: CartesianForm,
    /// g_wob, the observer's cut-off (rad/s); 20 in Table 2.
    pub g_wob: f64,
    /// M_n, the nominal mass (kg); 0.1 in Table 2. Used by `observer = "scalar_mass"`.
    pub nominal_mass: f64,
    /// Scalar M_n or M_x(q).
    #[serde(default)]
    pub observer: WobNominal,
    /// Reflected rotor inertia N^2 J_m (kg m^2) per joint in the nominal M(q) (see Method 2).
    #[serde(default)]
    pub rotor_inertia: [f64; 2],
}

impl Method1Config {
    /// Checks the gains and the optional constant inertias.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        positive(file, "law.kp", self.kp, "(1/s^2)")?;
        positive(file, "law.kd", self.kd, "(1/s)")?;
        if let Some(j) = self.nominal_inertia {
            all_positive(file, "law.nominal_inertia", &j, "kg m^2")?;
        }
        Ok(())
    }
}

impl Method2Config {
    /// Checks the gains and the rotor inertia.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        positive(file, "law.kp", self.kp, "(1/s^2)")?;
        positive(file, "law.kd", self.kd, "(1/s)")?;
        all_non_negative(file, "law.rotor_inertia", &self.rotor_inertia, "kg m^2")
    }
}

/// The largest g_wob T (observer cut-off times the control period) the discrete workspace
/// observer's loop tolerates.
///
/// Why (the discretization of `wob.rs`, in the HIL loop): the estimate is
/// F_dis_hat_k = z_k − g M x'_k and F_ref_k = M a_k + F_dis_hat_k, so the filter input
/// u = F_ref + g M x' = M a + z does not contain x' and the filter state z only integrates
/// M a. What closes a loop through the observer is the term −g M x'_k in the command. The
/// command computed from the sample at step k is applied from the plant's next tick (one
/// period of delay, `controller_phase`, see `microbox-method3.toml`) and held for one period
/// (ZOH), so on the nominal mass with the outer gains set to zero
///   x'_{k+1} = x'_k + (T / M) F_{k−1},  F_k = −g M x'_k + const,
/// whose characteristic polynomial is z^2 − z + g T. Its roots lie inside the unit circle
/// iff 0 < g T < 1 (Jury: |a0| = g T < 1, p(1) = g T > 0, p(−1) = 2 + g T > 0); at g T = 1 they
/// sit on it (|z|^2 = g T). The bound is the observer's alone: the outer PD, a filtered
/// velocity estimate or a mismatched nominal mass only take margin away, so it is necessary,
/// not sufficient. The test `the_observer_loop_bound_is_where_the_code_diverges` runs
/// `WorkspaceObserver` itself in this loop just below and just above it.
pub const WOB_MAX_G_TIMES_PERIOD: f64 = 1.0;

impl Method3Config {
    /// Checks the gains, the observer (its cut-off against the control period `period_s`,
    /// see [`WOB_MAX_G_TIMES_PERIOD`]) and the rotor inertia.
    pub fn validate(&self, file: &str, period_s: f64) -> Result<(), ScenarioError> {
        positive(file, "law.kp", self.kp, "(1/s^2)")?;
        positive(file, "law.kd", self.kd, "(1/s)")?;
        positive(file, "law.g_wob", self.g_wob, "rad/s")?;
        if self.g_wob * period_s >= WOB_MAX_G_TIMES_PERIOD {
            return Err(scenarios::checks::invalid(
                file,
                "law.g_wob",
                self.g_wob,
                &format!(
                    "must be below {:.1} rad/s = 1/T at the period T = {} s: the discrete workspace observer's loop (ZOH, one period of command delay) diverges for g_wob T >= 1 (derivation at WOB_MAX_G_TIMES_PERIOD, controller/src/laws/p002_workspace/config.rs)",
                    WOB_MAX_G_TIMES_PERIOD / period_s,
                    period_s
                ),
            ));
        }
        positive(file, "law.nominal_mass", self.nominal_mass, "kg")?;
        all_non_negative(file, "law.rotor_inertia", &self.rotor_inertia, "kg m^2")
    }
}
