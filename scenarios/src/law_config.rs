//! Settings tables of the control laws of papers 001 and 002 (`[controller.method2]`,
//! `[controller.method3]`, `[controller.ct_pid]`, `[controller.ct_pd_matsuoka]`) and of the
//! actuator interface the controller commands (`[controller.actuator]`).

use arm_model::Elbow;
use serde::{Deserialize, Serialize};

fn default_elbow() -> Elbow {
    Elbow::Positive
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

/// `[controller.method2]`: 002 eqs. (4.6)-(4.10), (4.14)-(4.17).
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

/// `[controller.method3]`: Direct Cartesian + workspace observer, 002 eqs. (4.18)-(4.21).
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

/// A known disturbance model tau_d = k(t) sign(q'), k_n(t) = A_n sin(omega t + phase) (001 eq. (7)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceConfig {
    /// A_n (N m), per joint.
    pub amplitude: [f64; 2],
    /// omega (rad/s).
    pub omega_rad_s: f64,
    /// Phase (rad).
    #[serde(default)]
    pub phase_rad: f64,
    /// sign(q') is evaluated as tanh(q' / this) (rad/s) so that the integrator sees a
    /// continuous right-hand side; 0 = the hard sign.
    #[serde(default = "default_sign_smoothing")]
    pub sign_smoothing_rad_s: f64,
}

fn default_sign_smoothing() -> f64 {
    1e-3
}

/// `[controller.ct_pid]`: computed-torque PID, 001 eq. (13).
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

/// `[controller.ct_pd_matsuoka]`: computed-torque "simple PD" (001, reconstructed per 001-17):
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

/// `[controller.actuator]`: what the controller commands. The controller knows the rig's
/// actuator interface from the scenario, not whether an emulator or a real drive is there.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "command", rename_all = "snake_case", deny_unknown_fields)]
pub enum ActuatorConfig {
    /// Joint torques (N m).
    #[default]
    JointTorque,
    /// Motor currents (A): i_ref = tau / (gear_ratio K_tn), 002 eq. (4.11).
    MotorCurrent {
        /// K_tn, the nominal torque constant (N m/A).
        torque_constant: f64,
        /// The nominal gear ratio (motor turns per joint turn).
        gear_ratio: f64,
    },
}
