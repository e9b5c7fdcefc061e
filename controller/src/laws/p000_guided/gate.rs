//! The safety gate of 000 eq. (1): joint n may move only if sgn(th_nd') = sgn(tau_act,n),
//! for both joints at once. Measured torques are noisy and the arm needs a little distance
//! to stop, so the sign must hold with a margin: a joint's condition turns true when the
//! matching torque exceeds `open_margin` and false again when it falls below
//! `close_margin` (ASSUMPTION: the paper compares bare signs). A joint that does not move
//! (sign 0) imposes nothing; a joint whose direction changes starts closed.

/// Eq. (1) with hysteresis.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectionGate {
    open_margin: f64,
    close_margin: f64,
    ok: [bool; 2],
    sign: [f64; 2],
}

impl DirectionGate {
    /// A closed gate with margins in N m.
    pub fn new(open_margin: f64, close_margin: f64) -> Self {
        Self {
            open_margin,
            close_margin,
            ok: [false; 2],
            sign: [0.0; 2],
        }
    }

    /// Judges this cycle: `sigma` are the signs of the joints' desired motion, `tau_act` the
    /// measured link torques. True if every joint may move.
    pub fn check(&mut self, sigma: [f64; 2], tau_act: [f64; 2]) -> bool {
        for n in 0..2 {
            if sigma[n] != self.sign[n] {
                self.ok[n] = false;
                self.sign[n] = sigma[n];
            }
            if sigma[n] == 0.0 {
                self.ok[n] = true;
                continue;
            }
            let along = sigma[n] * tau_act[n];
            self.ok[n] = if self.ok[n] {
                along > self.close_margin
            } else {
                along > self.open_margin
            };
        }
        self.ok[0] && self.ok[1]
    }

    /// Each joint's condition after the last check.
    pub fn joints(&self) -> [bool; 2] {
        self.ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_signs_must_match_with_margin_and_hysteresis() {
        let mut g = DirectionGate::new(0.4, 0.2);
        assert!(
            !g.check([1.0, -1.0], [0.3, -1.0]),
            "below the opening margin"
        );
        assert!(g.check([1.0, -1.0], [0.5, -1.0]));
        assert!(
            g.check([1.0, -1.0], [0.25, -1.0]),
            "hysteresis keeps it open"
        );
        assert!(!g.check([1.0, -1.0], [0.15, -1.0]));
        assert!(
            !g.check([1.0, -1.0], [0.3, -1.0]),
            "must exceed the opening margin again"
        );
        assert!(
            !g.check([1.0, -1.0], [1.0, 1.0]),
            "joint 2 pushed the wrong way"
        );
        assert!(
            g.check([1.0, 0.0], [1.0, 1.0]),
            "a still joint imposes nothing"
        );
        // A direction change starts closed even with a large torque of the old sign.
        assert!(g.check([1.0, 1.0], [1.0, 1.0]));
        assert!(!g.check([-1.0, 1.0], [1.0, 1.0]));
        assert_eq!(g.joints(), [false, true]);
    }
}
