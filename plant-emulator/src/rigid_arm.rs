//! The rigid-arm plant: the arm-model dynamics integrated with fixed RK4 sub-steps under a
//! zero-order-held joint torque, with an ideal holding brake.

use crate::loads::Loads;
use arm_model::{Arm, ArmParams, ArmState, Vec2};

/// The rigid 2-link arm, torques applied directly at the joints (SEEDS-SPEC §0.2).
#[derive(Debug, Clone)]
pub struct RigidArm {
    arm: Arm,
    state: ArmState,
    tau: Vec2,
    braked: bool,
    substeps: u32,
    q_at_brake: Vec2,
    moved_while_braked: f64,
    /// Friction, disturbance and motors beyond the plain arm (none by default).
    loads: Loads,
}

impl RigidArm {
    /// The arm at rest at `q0` with velocity `dq0`, braked until the first torque is applied.
    pub fn new(params: &ArmParams, q0: [f64; 2], dq0: [f64; 2], substeps: u32) -> Self {
        Self {
            arm: Arm::new(params),
            state: ArmState {
                q: Vec2::new(q0[0], q0[1]),
                dq: Vec2::new(dq0[0], dq0[1]),
            },
            tau: Vec2::zeros(),
            braked: true,
            substeps: substeps.max(1),
            q_at_brake: Vec2::new(q0[0], q0[1]),
            moved_while_braked: 0.0,
            loads: Loads::default(),
        }
    }

    /// The same arm with `loads` acting on it.
    pub fn with_loads(mut self, loads: Loads) -> Self {
        self.loads = loads;
        self
    }

    /// The loads (motor currents, motion time).
    pub fn loads(&self) -> &Loads {
        &self.loads
    }

    /// The loads, to set drive ripple.
    pub fn loads_mut(&mut self) -> &mut Loads {
        &mut self.loads
    }

    /// Applies motor current references (A) from now on (plants with motors) and releases
    /// the brake.
    pub fn set_motor_currents(&mut self, i_ref: Vec2) {
        self.loads.set_current_reference(i_ref);
        self.braked = false;
    }

    /// The arm model.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The true state.
    pub fn state(&self) -> ArmState {
        self.state
    }

    /// The torque being applied (zero while braked).
    pub fn applied_tau(&self) -> Vec2 {
        if self.braked {
            Vec2::zeros()
        } else if self.loads.has_motors() {
            self.loads.actuator_torque()
        } else {
            self.tau
        }
    }

    /// Whether the brake holds the joints.
    pub fn braked(&self) -> bool {
        self.braked
    }

    /// Applies `tau` (N m) from now on and releases the brake.
    pub fn set_torque(&mut self, tau: Vec2) {
        self.tau = tau;
        self.braked = false;
    }

    /// Zero torque and the holding brake. ASSUMPTION: an ideal holding brake that stops the
    /// joints at once and holds them (a drive's brake, not a damper).
    pub fn brake(&mut self) {
        if !self.braked {
            self.q_at_brake = self.state.q;
        }
        self.tau = Vec2::zeros();
        self.braked = true;
        self.state.dq = Vec2::zeros();
        self.loads.stop();
    }

    /// Plant truth: the largest joint displacement (rad) seen while the brake held, measured
    /// from where each braking began (what a safety test checks, not what a sensor says).
    pub fn moved_while_braked_rad(&self) -> f64 {
        self.moved_while_braked
    }

    /// Advances the plant by `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        if self.braked {
            self.state.dq = Vec2::zeros();
            let moved = (self.state.q - self.q_at_brake).abs().max();
            self.moved_while_braked = self.moved_while_braked.max(moved);
            return;
        }
        self.state = if self.loads.is_plain() {
            self.arm.integrate(self.state, self.tau, dt, self.substeps)
        } else {
            self.loads
                .integrate(&self.arm, self.state, self.tau, dt, self.substeps)
        };
    }
}
