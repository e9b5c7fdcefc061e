//! One worm/wheel mesh: a backlash dead zone around the worm's position seen at the wheel,
//! and beyond it a stiff unilateral contact (spring + damper along the line of action).

/// The contact law of one mesh, in wheel units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mesh {
    /// Contact stiffness at the wheel (N m/rad).
    pub stiffness: f64,
    /// Contact damping at the wheel (N m s/rad).
    pub damping: f64,
    /// Half the backlash (rad at the wheel).
    pub half_gap: f64,
}

impl Mesh {
    /// The torque the worm puts on the wheel when the worm's position at the wheel is `d`
    /// (rad) ahead of the wheel, closing at `d_rate` (rad/s): zero inside |d| <= half_gap,
    /// K (d -/+ half_gap) + D d' beyond, and never pulling (a contact only pushes).
    pub fn wheel_torque(&self, d: f64, d_rate: f64) -> f64 {
        if d > self.half_gap {
            (self.stiffness * (d - self.half_gap) + self.damping * d_rate).max(0.0)
        } else if d < -self.half_gap {
            (self.stiffness * (d + self.half_gap) + self.damping * d_rate).min(0.0)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const M: Mesh = Mesh {
        stiffness: 1e5,
        damping: 100.0,
        half_gap: 1e-3,
    };

    #[test]
    fn inside_the_backlash_there_is_no_torque() {
        assert_eq!(M.wheel_torque(0.0, 5.0), 0.0);
        assert_eq!(M.wheel_torque(0.9e-3, -5.0), 0.0);
        assert_eq!(M.wheel_torque(-0.9e-3, 5.0), 0.0);
    }

    #[test]
    fn beyond_it_the_contact_pushes_and_never_pulls() {
        assert!((M.wheel_torque(2e-3, 0.0) - 100.0).abs() < 1e-9);
        assert!((M.wheel_torque(-2e-3, 0.0) + 100.0).abs() < 1e-9);
        // Separating fast: the damper would pull; the contact gives zero instead.
        assert_eq!(M.wheel_torque(1.1e-3, -10.0), 0.0);
        assert_eq!(M.wheel_torque(-1.1e-3, 10.0), 0.0);
    }
}
