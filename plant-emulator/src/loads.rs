//! What acts on the rigid arm beyond the joint torque command: joint friction, Suresh's
//! disturbance (001 eq. (7)), and the Micro-Box rig's DC geared motors (their reflected rotor
//! inertia N^2 J_m and their speed-dependent torque). Integrated with classical RK4 in fixed
//! sub-steps, the loads evaluated at every stage:
//!   (M(q) + diag(N^2 J_m)) q'' = tau_in(q', t) − C(q, q') q' − G(q) − D q' − tau_f(q') − tau_d(t, q').

use crate::dc_motor::DcMotor;
use crate::disturbance::Disturbance;
use crate::friction::JointFriction;
use arm_model::{Arm, ArmState, Vec2};

/// The loads of one plant.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Loads {
    friction: Option<JointFriction>,
    disturbance: Option<Disturbance>,
    motors: Option<[DcMotor; 2]>,
    /// D/A output current references (A).
    i_dac: Vec2,
    /// Drive ripple added to the current this period (A).
    i_noise: Vec2,
    /// Time since the first applied command (s): the disturbance's clock.
    motion_time_s: f64,
    last_current: Vec2,
    last_torque: Vec2,
}

impl Loads {
    /// No loads: the plain rigid arm.
    pub fn new(
        friction: Option<JointFriction>,
        disturbance: Option<Disturbance>,
        motors: Option<[DcMotor; 2]>,
    ) -> Self {
        Self {
            friction,
            disturbance,
            motors,
            ..Self::default()
        }
    }

    /// True when nothing but the commanded joint torque acts (the plain rigid arm).
    pub fn is_plain(&self) -> bool {
        self.friction.is_none() && self.disturbance.is_none() && self.motors.is_none()
    }

    /// True when the plant takes motor currents.
    pub fn has_motors(&self) -> bool {
        self.motors.is_some()
    }

    /// Takes new current references (A), through each motor's D/A.
    pub fn set_current_reference(&mut self, i_ref: Vec2) {
        if let Some(m) = &self.motors {
            self.i_dac = Vec2::new(m[0].dac(i_ref[0]), m[1].dac(i_ref[1]));
        }
    }

    /// Drive ripple for the coming period (A).
    pub fn set_current_noise(&mut self, i_noise: Vec2) {
        self.i_noise = i_noise;
    }

    /// Zero current reference (the brake).
    pub fn stop(&mut self) {
        self.i_dac = Vec2::zeros();
        self.last_current = Vec2::zeros();
        self.last_torque = Vec2::zeros();
    }

    /// Armature currents at the start of the last sub-step (A).
    pub fn currents(&self) -> Vec2 {
        self.last_current
    }

    /// Actuator torque at the start of the last sub-step (N m).
    pub fn actuator_torque(&self) -> Vec2 {
        self.last_torque
    }

    /// Motion time (s).
    pub fn motion_time_s(&self) -> f64 {
        self.motion_time_s
    }

    fn actuator(&self, tau_cmd: Vec2, dq: Vec2) -> (Vec2, Vec2) {
        match &self.motors {
            None => (tau_cmd, Vec2::zeros()),
            Some(m) => {
                let i = Vec2::new(
                    m[0].current(self.i_dac[0] + self.i_noise[0], dq[0]),
                    m[1].current(self.i_dac[1] + self.i_noise[1], dq[1]),
                );
                (
                    Vec2::new(m[0].joint_torque(i[0]), m[1].joint_torque(i[1])),
                    i,
                )
            }
        }
    }

    fn acceleration(&self, arm: &Arm, q: Vec2, dq: Vec2, t: f64, tau_cmd: Vec2) -> Vec2 {
        let (tau_in, _) = self.actuator(tau_cmd, dq);
        let mut rhs = tau_in - arm.coriolis(q, dq) - arm.gravity(q) - arm.damping(dq);
        if let Some(f) = &self.friction {
            rhs -= f.torque(dq);
        }
        if let Some(d) = &self.disturbance {
            rhs -= d.torque(t, dq);
        }
        let mut m = arm.mass_matrix(q);
        if let Some(mot) = &self.motors {
            m[(0, 0)] += mot[0].reflected_inertia();
            m[(1, 1)] += mot[1].reflected_inertia();
        }
        let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
        Vec2::new(
            (m[(1, 1)] * rhs[0] - m[(0, 1)] * rhs[1]) / det,
            (m[(0, 0)] * rhs[1] - m[(1, 0)] * rhs[0]) / det,
        )
    }

    /// Advances `s` by `dt` in `n_sub` RK4 sub-steps under the held command `tau_cmd` (joint
    /// torques; ignored when the plant has motors, which use their current references).
    pub fn integrate(
        &mut self,
        arm: &Arm,
        s: ArmState,
        tau_cmd: Vec2,
        dt: f64,
        n_sub: u32,
    ) -> ArmState {
        let n = n_sub.max(1);
        let h = dt / f64::from(n);
        let mut st = s;
        for _ in 0..n {
            let t = self.motion_time_s;
            let (torque, current) = self.actuator(tau_cmd, st.dq);
            self.last_torque = torque;
            self.last_current = current;
            let f = |q: Vec2, dq: Vec2, tt: f64| (dq, self.acceleration(arm, q, dq, tt, tau_cmd));
            let (k1q, k1v) = f(st.q, st.dq, t);
            let (k2q, k2v) = f(st.q + k1q * (0.5 * h), st.dq + k1v * (0.5 * h), t + 0.5 * h);
            let (k3q, k3v) = f(st.q + k2q * (0.5 * h), st.dq + k2v * (0.5 * h), t + 0.5 * h);
            let (k4q, k4v) = f(st.q + k3q * h, st.dq + k3v * h, t + h);
            st = ArmState {
                q: st.q + (k1q + (k2q + k3q) * 2.0 + k4q) * (h / 6.0),
                dq: st.dq + (k1v + (k2v + k3v) * 2.0 + k4v) * (h / 6.0),
            };
            self.motion_time_s += h;
        }
        st
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rigid_plant::FrictionConfig;
    use arm_model::ArmParams;

    fn suresh() -> Arm {
        Arm::new(
            &ArmParams::from_toml_str(scenarios::builtin_arm("suresh").unwrap(), "suresh").unwrap(),
        )
    }

    #[test]
    fn without_loads_it_matches_the_arm_models_integrator() {
        let arm = suresh();
        let s = ArmState {
            q: Vec2::new(-1.0, 0.4),
            dq: Vec2::new(0.2, -0.1),
        };
        let tau = Vec2::new(3.0, 0.2);
        let mut plain = Loads::default();
        let a = plain.integrate(&arm, s, tau, 1e-3, 10);
        let b = arm.integrate(s, tau, 1e-3, 10);
        assert!((a.q - b.q).norm() < 1e-14 && (a.dq - b.dq).norm() < 1e-12);
    }

    #[test]
    fn coulomb_friction_takes_energy_out_of_a_free_swing() {
        let arm = suresh();
        let s0 = ArmState {
            q: Vec2::new(-1.0, 0.4),
            dq: Vec2::zeros(),
        };
        let mut free = Loads::default();
        let mut rub = Loads::new(
            Some(JointFriction::from_config(&FrictionConfig {
                viscous: [0.0, 0.0],
                coulomb: [0.3, 0.1],
                coulomb_smoothing_rad_s: 1e-2,
            })),
            None,
            None,
        );
        let (mut a, mut b) = (s0, s0);
        for _ in 0..1000 {
            a = free.integrate(&arm, a, Vec2::zeros(), 1e-3, 10);
            b = rub.integrate(&arm, b, Vec2::zeros(), 1e-3, 10);
        }
        let e = |s: ArmState| arm.kinetic_energy(s.q, s.dq) + arm.potential_energy(s.q);
        assert!(e(b) < e(a) - 1e-3, "{} vs {}", e(b), e(a));
    }
}
