//! One actively constrained joint (000 Sec. 2.1, Fig. 1) as physics: a worm wheel on the joint
//! shaft meshing with two worms, alpha and beta (or one worm: the single-worm baseline), each
//! turned by its own geared DC motor. Each mesh has backlash and a stiff contact; thread
//! friction sticks and slips (Karnopp: a worm at rest stays at rest while static friction can
//! hold it). The wheel moves only where both worms let it: self-locking emerges from
//! mu > tan(gamma), it is not imposed.
//!
//! Sign conventions: theta (wheel) and every worm angle advance in the same sense, a worm
//! angle phi sits at phi / N on the wheel (N = r_theta / (r_worm tan gamma)); a mesh torque
//! is positive when it pushes the wheel toward +theta. Alpha starts against the wheel's
//! "+" flank (it pushes +), beta against the "-" flank (it pushes -), so the wheel is
//! clamped between them.

use super::config::WormMotorConfig;
use super::friction::ThreadFriction;
use super::mesh::Mesh;
use super::motor::WormMotor;
use scenarios::WormJointTable;

/// One worm and its motor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Worm {
    /// Worm shaft angle (rad).
    pub angle: f64,
    /// Worm shaft speed (rad/s).
    pub rate: f64,
    /// Its motor and current loop.
    pub motor: WormMotor,
    friction: ThreadFriction,
    inertia: f64,
    damping: f64,
    /// Worm turns per wheel turn.
    reduction: f64,
}

impl Worm {
    /// The worm's position seen at the wheel (rad).
    pub fn at_wheel(&self) -> f64 {
        self.angle / self.reduction
    }

    /// One sub-step under motor torque `t_m` with the mesh pushing the wheel with axial force
    /// `f_ax` (semi-implicit Euler; Karnopp stiction at rest).
    fn advance(&mut self, f_ax: f64, dt: f64) {
        let t_m = self.motor.torque();
        let w = self.rate;
        if w != 0.0 {
            let load = self.friction.sliding_load(f_ax, w, w / self.reduction);
            let w_new = w + dt * (t_m - self.damping * w - load) / self.inertia;
            // Friction cannot reverse a motion within a step: crossing zero means stopping;
            // the next step decides between sticking and breaking away.
            self.rate = if w_new * w < 0.0 { 0.0 } else { w_new };
        } else {
            let (lo, hi) = self.friction.stick_range(f_ax);
            if t_m < lo || t_m > hi {
                // Break away against the largest load static friction can give.
                let load = t_m.clamp(lo, hi);
                self.rate = dt * (t_m - load) / self.inertia;
            }
        }
        self.angle += dt * self.rate;
    }
}

/// One dual-worm (or single-worm) joint: the wheel side, up to the link compliance.
#[derive(Debug, Clone, PartialEq)]
pub struct WormJoint {
    /// Wheel (and joint shaft) angle (rad): what the joint encoder reads.
    pub theta: f64,
    /// Wheel speed (rad/s).
    pub rate: f64,
    inertia: f64,
    damping: f64,
    r_theta: f64,
    mesh: Mesh,
    worms: [Worm; 2],
    count: usize,
    mesh_torque: [f64; 2],
}

impl WormJoint {
    fn worm(t: &WormJointTable, w: usize, motor: &WormMotorConfig) -> Worm {
        Worm {
            angle: 0.0,
            rate: 0.0,
            motor: WormMotor::new(motor),
            friction: ThreadFriction::new(
                t.mu_static[w],
                t.mu_dynamic[w],
                t.epsilon,
                t.lead_angle,
                t.r_worm[w],
            ),
            inertia: t.j_worm[w],
            damping: t.c_worm[w],
            reduction: t.reduction(w),
        }
    }

    /// A dual-worm joint at wheel angle `theta0`, alpha touching the wheel's "+" flank and
    /// beta its "-" flank (no preload yet: the following worm's motor makes it).
    pub fn dual(t: &WormJointTable, mesh: Mesh, motor: &WormMotorConfig, theta0: f64) -> Self {
        let mut a = Self::worm(t, 0, motor);
        let mut b = Self::worm(t, 1, motor);
        a.angle = (theta0 + mesh.half_gap) * a.reduction;
        b.angle = (theta0 - mesh.half_gap) * b.reduction;
        Self::with(t, mesh, [a, b], 2, theta0)
    }

    /// The single-worm baseline: one worm (Table 3's alpha) with ordinary backlash, centred in
    /// its gap (ASSUMPTION: the start position inside the backlash is not known).
    pub fn single(t: &WormJointTable, mesh: Mesh, motor: &WormMotorConfig, theta0: f64) -> Self {
        let mut a = Self::worm(t, 0, motor);
        a.angle = theta0 * a.reduction;
        let b = Self::worm(t, 1, motor);
        Self::with(t, mesh, [a, b], 1, theta0)
    }

    fn with(t: &WormJointTable, mesh: Mesh, worms: [Worm; 2], count: usize, theta0: f64) -> Self {
        Self {
            theta: theta0,
            rate: 0.0,
            inertia: t.j_theta,
            damping: t.c_theta,
            r_theta: t.r_theta,
            mesh,
            worms,
            count,
            mesh_torque: [0.0; 2],
        }
    }

    /// How many worms drive this joint (2, or 1 for the baseline).
    pub fn worm_count(&self) -> usize {
        self.count
    }

    /// Worm `w` (0 alpha, 1 beta).
    pub fn worm_state(&self, w: usize) -> &Worm {
        &self.worms[w.min(1)]
    }

    /// Sets the torque demand of worm `w`'s motor (N m at the worm); ignored for a worm the
    /// joint does not have.
    pub fn set_motor_torque(&mut self, w: usize, tau: f64) {
        if w < self.count {
            self.worms[w].motor.set_torque_demand(tau);
        }
    }

    /// Cuts every motor (the worms self-lock).
    pub fn unpower(&mut self) {
        for w in self.worms.iter_mut() {
            w.motor.unpower();
        }
    }

    /// Armature current of worm `w`'s motor (A; 0 for a worm the joint does not have).
    pub fn motor_current(&self, w: usize) -> f64 {
        if w < self.count {
            self.worms[w].motor.current()
        } else {
            0.0
        }
    }

    /// Mesh torques on the wheel at the last sub-step (N m; + pushes toward +theta).
    pub fn mesh_torques(&self) -> [f64; 2] {
        self.mesh_torque
    }

    /// The interval [lower, upper] the worms confine the wheel to (contact onset, rad): every
    /// worm keeps the wheel within its backlash gap. For the clamped dual-worm joint it has
    /// nearly zero width; for the single worm it is the backlash.
    pub fn bounds(&self) -> (f64, f64) {
        let h = self.mesh.half_gap;
        let mut lo = f64::NEG_INFINITY;
        let mut hi = f64::INFINITY;
        for w in &self.worms[..self.count] {
            lo = lo.max(w.at_wheel() - h);
            hi = hi.min(w.at_wheel() + h);
        }
        (lo, hi)
    }

    /// One physics sub-step of `dt` with the link applying `tau_link` (N m) to the wheel.
    /// The contact dampers act on the wheel's own rate implicitly (they may be strong against
    /// the light wheel); everything else is semi-implicit Euler.
    pub fn step(&mut self, tau_link: f64, dt: f64) {
        let (th, dth) = (self.theta, self.rate);
        let mut explicit = 0.0;
        let mut damping = 0.0;
        for (k, w) in self.worms[..self.count].iter_mut().enumerate() {
            let tau = self
                .mesh
                .wheel_torque(w.at_wheel() - th, w.rate / w.reduction - dth);
            self.mesh_torque[k] = tau;
            if tau != 0.0 {
                // In contact: tau = spring + D (p' - th'); keep D th' for the implicit part.
                explicit += tau + self.mesh.damping * dth;
                damping += self.mesh.damping;
            }
            w.motor.step(w.rate, dt);
            w.advance(tau / self.r_theta, dt);
        }
        let h = dt / self.inertia;
        self.rate = (dth + h * (explicit + tau_link - self.damping * dth)) / (1.0 + h * damping);
        self.theta += dt * self.rate;
    }
}
