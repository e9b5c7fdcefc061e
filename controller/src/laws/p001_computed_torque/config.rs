//! The settings tables of paper 001's laws (`[law]` for `ct_pid`, `ct_pd_matsuoka`) and their
//! validation; every message names the file and the `law.` field.

use arm_model::Elbow;
use scenarios::checks::{all_non_negative, invalid, non_negative, positive};
use scenarios::{DisturbanceConfig, ScenarioError};
use serde::{Deserialize, Serialize};

fn default_elbow() -> Elbow {
    Elbow::Positive
}

/// `[law]` of `law = "ct_pid"`: computed-torque PID, 001 eq. (13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CtPidConfig {
    /// k_p (1/s^2).
    pub kp: f64,
    /// k_v (1/s).
    pub kv: f64,
    /// k_i (1/s^3).
    pub ki: f64,
    /// IK branch for Cartesian references.
    #[serde(default = "default_elbow")]
    pub elbow: Elbow,
    /// V_n of F(q') = V q' (001 eq. (6)) in the nominal N(q, q') (N m s/rad).
    #[serde(default)]
    pub viscous_friction: [f64; 2],
    /// The tau_d of eq. (13) as printed: the law cancels a disturbance it knows. Absent =
    /// the nominal law (the disturbance only in the plant).
    #[serde(default)]
    pub cancel_disturbance: Option<DisturbanceConfig>,
}

/// `[law]` of `law = "ct_pd_matsuoka"`: computed-torque "simple PD" (001, reconstructed per 001-17):
/// tau = M(q) [k (q_d − q) − b q'] + N(q, q').
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CtPdConfig {
    /// k, the "stiffness" (1/s^2).
    pub k: f64,
    /// b, the "damping coefficient" (1/s).
    pub b: f64,
    /// IK branch for Cartesian references.
    #[serde(default = "default_elbow")]
    pub elbow: Elbow,
    /// V_n of F(q') = V q' (001 eq. (6)) in the nominal N(q, q') (N m s/rad).
    #[serde(default)]
    pub viscous_friction: [f64; 2],
}

impl CtPidConfig {
    /// Checks the gains (Routh: k_v k_p > k_i), the friction and any cancelled disturbance.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        positive(file, "law.kp", self.kp, "(1/s^2)")?;
        positive(file, "law.kv", self.kv, "(1/s)")?;
        non_negative(file, "law.ki", self.ki, "(1/s^3)")?;
        if self.kv * self.kp <= self.ki {
            return Err(invalid(
                file,
                "law.ki",
                self.ki,
                "must be < kv kp: e''' + kv e'' + kp e' + ki e = 0 is unstable otherwise (Routh)",
            ));
        }
        all_non_negative(file, "law.viscous_friction", &self.viscous_friction, "N m s/rad")?;
        if let Some(d) = &self.cancel_disturbance {
            d.validate("law.cancel_disturbance", file)?;
        }
        Ok(())
    }
}

impl CtPdConfig {
    /// Checks the gains and the friction.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        positive(file, "law.k", self.k, "(1/s^2)")?;
        positive(file, "law.b", self.b, "(1/s)")?;
        all_non_negative(file, "law.viscous_friction", &self.viscous_friction, "N m s/rad")
    }
}
