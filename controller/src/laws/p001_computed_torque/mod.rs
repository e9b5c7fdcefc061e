//! Paper 001 (Suresh): the computed-torque PID of eq. (13) and the computed-torque "simple PD"
//! on the Matsuoka oscillator, the nominal model terms they cancel, their settings tables and
//! their constructors for the law registry.

pub mod config;
mod ct_pd;
mod ct_pid;
mod nominal;

pub use config::{CtPdConfig, CtPidConfig};
pub use ct_pd::CtPd;
pub use ct_pid::CtPid;
pub use nominal::n_vector;

use super::tracking::{tracks_by_step, v2, Tracking};
use super::ControlLaw;
use arm_model::Arm;
use scenarios::{Scenario, ScenarioError};

tracks_by_step!(CtPid, CtPd);

/// `law = "ct_pid"` from the scenario's `[law]` table, on the nominal `arm`.
pub fn ct_pid(s: &Scenario, arm: &Arm, file: &str) -> Result<Box<dyn ControlLaw>, ScenarioError> {
    let m: CtPidConfig = s.law_settings(file)?;
    m.validate(file)?;
    let law = CtPid::new(
        arm.clone(),
        m.kp,
        m.kv,
        m.ki,
        m.elbow,
        v2(m.viscous_friction),
        m.cancel_disturbance.as_ref().map(scenarios::DisturbanceConfig::model),
    );
    let description = format!(
        "ct_pid({})",
        if law.cancels_disturbance() {
            "tau_d in the law"
        } else {
            "nominal model, tau_d in the plant only"
        }
    );
    Ok(Box::new(Tracking::new(law, arm, "ct_pid", description, m.elbow)))
}

/// `law = "ct_pd_matsuoka"` from the scenario's `[law]` table, on the nominal `arm`.
pub fn ct_pd_matsuoka(
    s: &Scenario,
    arm: &Arm,
    file: &str,
) -> Result<Box<dyn ControlLaw>, ScenarioError> {
    let m: CtPdConfig = s.law_settings(file)?;
    m.validate(file)?;
    let law = CtPd::new(arm.clone(), m.k, m.b, m.elbow, v2(m.viscous_friction));
    Ok(Box::new(Tracking::new(
        law,
        arm,
        "ct_pd_matsuoka",
        "ct_pd_matsuoka".to_string(),
        m.elbow,
    )))
}
