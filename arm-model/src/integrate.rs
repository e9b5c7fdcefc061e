//! The rigid-arm integrator of the plant emulator and its offline replay: classical RK4
//! under a zero-order-hold joint torque.

use crate::{Arm, Vec2};

/// Joint state of the arm: angles q (rad, frame A) and rates q' (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmState {
    pub q: Vec2,
    pub dq: Vec2,
}

impl Arm {
    /// One classical RK4 step of length dt under constant joint torque tau (zero-order hold).
    /// The state derivative is (q', q'') with q'' from [`Arm::forward_dynamics`].
    pub fn rk4_step(&self, s: ArmState, tau: Vec2, dt: f64) -> ArmState {
        let f = |q: Vec2, dq: Vec2| (dq, self.forward_dynamics(q, dq, tau));
        let half = 0.5 * dt;
        let (k1q, k1v) = f(s.q, s.dq);
        let (k2q, k2v) = f(s.q + k1q * half, s.dq + k1v * half);
        let (k3q, k3v) = f(s.q + k2q * half, s.dq + k2v * half);
        let (k4q, k4v) = f(s.q + k3q * dt, s.dq + k3v * dt);
        let sixth = dt / 6.0;
        ArmState {
            q: s.q + (k1q + (k2q + k3q) * 2.0 + k4q) * sixth,
            dq: s.dq + (k1v + (k2v + k3v) * 2.0 + k4v) * sixth,
        }
    }

    /// `n_sub` equal RK4 sub-steps covering dt under constant tau (`n_sub = 0` is taken as 1).
    pub fn integrate(&self, s: ArmState, tau: Vec2, dt: f64, n_sub: u32) -> ArmState {
        let n = n_sub.max(1);
        let h = dt / f64::from(n);
        let mut state = s;
        for _ in 0..n {
            state = self.rk4_step(state, tau, h);
        }
        state
    }
}
