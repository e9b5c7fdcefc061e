//! The whole dual-worm arm of paper 000 as physics: two worm joints (wheel side), a torsional
//! compliance per joint, and the rigid links of `arm` carrying the handle at the tip
//! (000 eq. (3) on the link side: M q'' + V_m q' = -tau_act + J^T F_u, horizontal plane).
//! Integrated with small fixed semi-implicit Euler sub-steps (the contact is stiff).

use super::compliance::LinkSpring;
use super::config::DualWormPlantConfig;
use super::joint::WormJoint;
use super::mesh::Mesh;
use arm_model::{Arm, ArmParams, Vec2};

/// Which joints the arm has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveKind {
    /// Two worms per joint, backlash cancelled (000).
    DualWorm,
    /// One worm per joint, ordinary backlash (the baseline).
    SingleWorm,
}

/// The true state of the arm at one instant, for reports and the truth counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmTruth {
    /// Link angles (rad).
    pub q: Vec2,
    /// Link rates (rad/s).
    pub dq: Vec2,
    /// Wheel (encoder-side) angles (rad).
    pub theta: Vec2,
    /// Link torques through the compliance, what the gauges measure (N m).
    pub tau_act: Vec2,
    /// Tip (handle) position (m).
    pub tip: Vec2,
}

/// The emulated dual-worm (or single-worm) arm.
#[derive(Debug, Clone)]
pub struct DualWormArm {
    arm: Arm,
    joints: [WormJoint; 2],
    springs: [LinkSpring; 2],
    q: Vec2,
    dq: Vec2,
    handle_force: Vec2,
    tau_act: Vec2,
    tau_act_mean: Vec2,
    substep_s: f64,
}

impl DualWormArm {
    /// The arm of `params` with the joints of `cfg`, at rest at link angles `q0` (rad) with the
    /// springs relaxed; every motor unpowered.
    pub fn new(
        params: &ArmParams,
        cfg: &DualWormPlantConfig,
        kind: DriveKind,
        q0: [f64; 2],
    ) -> Self {
        let mesh = Mesh {
            stiffness: cfg.mesh_stiffness,
            damping: cfg.mesh_damping,
            half_gap: 0.5 * cfg.backlash_deg.to_radians(),
        };
        let joint = |n: usize| match kind {
            DriveKind::DualWorm => WormJoint::dual(&cfg.joint, mesh, &cfg.motor, q0[n]),
            DriveKind::SingleWorm => WormJoint::single(&cfg.joint, mesh, &cfg.motor, q0[n]),
        };
        let spring = |n: usize| {
            let s = LinkSpring {
                stiffness: cfg.link_stiffness[n],
                damping: cfg.link_damping[n],
            };
            if cfg.link_compliance {
                s
            } else {
                s.stiffened(cfg.rigid_link_stiffness)
            }
        };
        Self {
            arm: Arm::new(params),
            joints: [joint(0), joint(1)],
            springs: [spring(0), spring(1)],
            q: Vec2::new(q0[0], q0[1]),
            dq: Vec2::zeros(),
            handle_force: Vec2::zeros(),
            tau_act: Vec2::zeros(),
            tau_act_mean: Vec2::zeros(),
            substep_s: 1.0 / cfg.substep_hz,
        }
    }

    /// The rigid-link model.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// Joint `n`'s wheel side.
    pub fn joint(&self, n: usize) -> &WormJoint {
        &self.joints[n.min(1)]
    }

    /// Joint `n`'s wheel side, mutable (motor commands).
    pub fn joint_mut(&mut self, n: usize) -> &mut WormJoint {
        &mut self.joints[n.min(1)]
    }

    /// The compliance of joint `n`.
    pub fn spring(&self, n: usize) -> LinkSpring {
        self.springs[n.min(1)]
    }

    /// The user force at the handle from now on (N).
    pub fn set_handle_force(&mut self, f: Vec2) {
        self.handle_force = f;
    }

    /// Cuts every motor.
    pub fn unpower(&mut self) {
        for j in self.joints.iter_mut() {
            j.unpower();
        }
    }

    /// The true state now.
    pub fn truth(&self) -> ArmTruth {
        ArmTruth {
            q: self.q,
            dq: self.dq,
            theta: Vec2::new(self.joints[0].theta, self.joints[1].theta),
            tau_act: self.link_torques(),
            tip: self.arm.forward(self.q),
        }
    }

    fn link_torques(&self) -> Vec2 {
        let t = |n: usize| {
            let j = &self.joints[n];
            self.springs[n].torque(j.theta, j.rate, self.q[n], self.dq[n])
        };
        Vec2::new(t(0), t(1))
    }

    /// The link torques averaged over the last [`DualWormArm::step`] (N m): the user's torque
    /// as the joint felt it over that interval, free of the sub-millisecond ringing of a
    /// contact impact.
    pub fn mean_link_torques(&self) -> Vec2 {
        self.tau_act_mean
    }

    /// The torques the drives put on the wheels at the last sub-step (N m).
    pub fn drive_torques(&self) -> Vec2 {
        let s = |n: usize| self.joints[n].mesh_torques().iter().sum::<f64>();
        Vec2::new(s(0), s(1))
    }

    /// One sub-step of `dt` seconds.
    fn substep(&mut self, dt: f64) {
        let tau_act = self.link_torques();
        self.tau_act = tau_act;
        for n in 0..2 {
            self.joints[n].step(tau_act[n], dt);
        }
        // Link side, 000 eq. (3) with the drive replaced by the compliance: the links feel
        // -tau_act from the wheels and J^T F_u from the handle; horizontal plane (G = 0 when
        // the arm file's gravity is 0). The joint damping C_ftheta acts at the wheels.
        let q = self.q;
        let rhs = -tau_act + self.arm.jacobian(q).transpose() * self.handle_force
            - self.arm.coriolis(q, self.dq)
            - self.arm.gravity(q);
        let m = self.arm.mass_matrix(q);
        let (m11, m12, m22) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
        let det = m11 * m22 - m12 * m12;
        let ddq = Vec2::new(
            (m22 * rhs[0] - m12 * rhs[1]) / det,
            (m11 * rhs[1] - m12 * rhs[0]) / det,
        );
        self.dq += ddq * dt;
        self.q += self.dq * dt;
    }

    /// Advances the arm by `dt` seconds in equal sub-steps no longer than the configured one.
    pub fn step(&mut self, dt: f64) {
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let n = (dt / self.substep_s).ceil().max(1.0);
        let h = dt / n;
        let mut sum = Vec2::zeros();
        for _ in 0..n as u64 {
            self.substep(h);
            sum += self.tau_act;
        }
        self.tau_act_mean = sum / n;
    }
}
