//! Paper 002 (Micro-Box 2000): Method 1 (inverse kinematics + independent joint PD), Method 2
//! (Direct Cartesian) and Method 3 (Direct Cartesian + workspace observer), their settings
//! tables, and their constructors for the law registry.

pub mod config;
mod method1;
mod method2;
mod method3;
mod wob;

#[cfg(test)]
mod tests;

pub use config::{CartesianForm, Method1Config, Method2Config, Method3Config, WobNominal};
pub use method1::Method1;
pub use method2::{CartesianCommand, Method2};
pub use method3::Method3;
pub use wob::WorkspaceObserver;

use super::tracking::{tracks_by_step, v2, Tracking};
use super::ControlLaw;
use arm_model::{Arm, Elbow};
use scenarios::{Scenario, ScenarioError};

tracks_by_step!(Method1, Method2, Method3);

/// `law = "method1"` from the scenario's `[law]` table, on the nominal `arm`.
pub fn method1(s: &Scenario, arm: &Arm, file: &str) -> Result<Box<dyn ControlLaw>, ScenarioError> {
    let m: Method1Config = s.law_settings(file)?;
    m.validate(file)?;
    let mut law = Method1::new(arm.clone(), m.kp, m.kd, m.elbow);
    law.nominal_inertia = m.nominal_inertia.map(v2);
    let description = match law.nominal_inertia {
        Some(j) => format!(
            "method1(independent joints, J_n = [{}, {}] kg m^2)",
            j[0], j[1]
        ),
        None => "method1(computed torque on the nominal model)".to_string(),
    };
    Ok(Box::new(Tracking::new(law, arm, "method1", description, m.elbow)))
}

/// `law = "method2"` from the scenario's `[law]` table, on the nominal `arm`.
pub fn method2(s: &Scenario, arm: &Arm, file: &str) -> Result<Box<dyn ControlLaw>, ScenarioError> {
    let m: Method2Config = s.law_settings(file)?;
    m.validate(file)?;
    let mut law = Method2::new(arm.clone(), m.kp, m.kd, m.form);
    law.rotor_inertia = v2(m.rotor_inertia);
    let description = format!("method2({:?})", law.form).to_lowercase();
    Ok(Box::new(Tracking::new(law, arm, "method2", description, Elbow::Positive)))
}

/// `law = "method3"` from the scenario's `[law]` table, on the nominal `arm`.
pub fn method3(s: &Scenario, arm: &Arm, file: &str) -> Result<Box<dyn ControlLaw>, ScenarioError> {
    let m: Method3Config = s.law_settings(file)?;
    m.validate(file, s.timing.period_ns() as f64 * 1e-9)?;
    let mut law = Method3::new(
        arm.clone(),
        m.kp,
        m.kd,
        m.form,
        m.g_wob,
        m.nominal_mass,
        m.observer,
    );
    law.set_rotor_inertia(v2(m.rotor_inertia));
    let description =
        format!("method3({:?} core, {:?} WOB)", law.core_form(), law.wob.nominal).to_lowercase();
    Ok(Box::new(Tracking::new(law, arm, "method3", description, Elbow::Positive)))
}
