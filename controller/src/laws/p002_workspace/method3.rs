//! 002 Method 3: Direct Cartesian + workspace observer. F_ref = M_x a + F_dis_hat,
//! tau = J^T F_ref (Fig. 13, SEEDS-SPEC §3.2), with the observer's nominal inertia the literal
//! scalar M_n or M_x(q) (errata 002-7, 002-17).

use super::method2::Method2;
use super::wob::WorkspaceObserver;
use crate::laws::{LawError, LawInput, LawOutput};
use arm_model::Arm;
use super::config::{CartesianForm, WobNominal};

/// Method 2's core plus the observer.
#[derive(Debug, Clone)]
pub struct Method3 {
    core: Method2,
    /// The workspace observer.
    pub wob: WorkspaceObserver,
}

impl Method3 {
    /// Method 3 on the nominal `arm`.
    pub fn new(
        arm: Arm,
        kp: f64,
        kd: f64,
        form: CartesianForm,
        g_wob: f64,
        nominal_mass: f64,
        nominal: WobNominal,
    ) -> Self {
        Self {
            core: Method2::new(arm, kp, kd, form),
            wob: WorkspaceObserver::new(g_wob, nominal_mass, nominal),
        }
    }

    /// Adds the reflected rotor inertia to the core's nominal M(q) diagonal (kg m^2).
    pub fn set_rotor_inertia(&mut self, rotor_inertia: arm_model::Vec2) {
        self.core.rotor_inertia = rotor_inertia;
    }

    /// The Direct Cartesian core's form.
    pub fn core_form(&self) -> CartesianForm {
        self.core.form
    }

    /// One step.
    pub fn step(&mut self, input: &LawInput, dt: f64) -> Result<LawOutput, LawError> {
        let r = input.reference.cartesian(self.core.arm());
        let c = self.core.command(input.q, input.dq, &r)?;
        // Fig. 13: F_ref = M_x a + F_dis_hat.
        let f_hat = self.wob.observe(c.tip_velocity, &c.mx, dt);
        let f_ref = c.force + f_hat;
        self.wob.commit(f_ref, c.tip_velocity, &c.mx);
        Ok(LawOutput {
            tau: c.jacobian.transpose() * f_ref + c.tau_extra,
            q_ref: crate::laws::tracking::q_ref_for_telemetry(self.core.arm(), &input.reference, input.q),
        })
    }
}
