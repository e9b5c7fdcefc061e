//! The XY step tests of 002 Figs. 7-10: from the start point (0.24, 0) a step to each target,
//! held, then a step back to the start, held, so that every step starts from the same pose.

use super::CartesianRef;
use arm_model::Vec2;
use scenarios::{XyStepsConfig, MAX_STEP_TARGETS};

/// A piecewise-constant tip reference (velocity and acceleration zero: a true step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct XySteps {
    /// Start point (m).
    pub start: Vec2,
    targets: [Vec2; MAX_STEP_TARGETS],
    count: usize,
    /// Rest at the start before the first step (s).
    pub hold_s: f64,
    /// Each target and each return lasts this long (s).
    pub dwell_s: f64,
}

impl XySteps {
    /// From the scenario's settings (at most [`MAX_STEP_TARGETS`] targets are kept).
    pub fn from_config(c: &XyStepsConfig) -> Self {
        let mut targets = [Vec2::zeros(); MAX_STEP_TARGETS];
        let count = c.targets.len().min(MAX_STEP_TARGETS);
        for (slot, t) in targets.iter_mut().zip(c.targets.iter()) {
            *slot = Vec2::new(t[0], t[1]);
        }
        Self {
            start: Vec2::new(c.start[0], c.start[1]),
            targets,
            count,
            hold_s: c.hold_s,
            dwell_s: c.dwell_s,
        }
    }

    /// The targets.
    pub fn targets(&self) -> &[Vec2] {
        &self.targets[..self.count]
    }

    /// When the step to target `i` begins (s).
    pub fn step_time_s(&self, i: usize) -> f64 {
        self.hold_s + 2.0 * i as f64 * self.dwell_s
    }

    /// Hold, then target and return for every target.
    pub fn duration_s(&self) -> f64 {
        self.step_time_s(self.count)
    }

    /// The reference at `t` (s).
    pub fn sample(&self, t: f64) -> CartesianRef {
        let p = if t < self.hold_s {
            self.start
        } else {
            let slot = ((t - self.hold_s) / self.dwell_s).floor() as usize;
            match (slot % 2, slot / 2) {
                (0, i) if i < self.count => self.targets[i],
                _ => self.start,
            }
        };
        CartesianRef {
            p,
            v: Vec2::zeros(),
            a: Vec2::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_target_is_held_then_the_start_again() {
        let s = XySteps::from_config(&XyStepsConfig {
            start: [0.24, 0.0],
            targets: vec![[0.1, 0.2], [-0.1, 0.2]],
            hold_s: 1.0,
            dwell_s: 2.0,
        });
        assert_eq!(s.sample(0.5).p, Vec2::new(0.24, 0.0));
        assert_eq!(s.sample(1.5).p, Vec2::new(0.1, 0.2));
        assert_eq!(s.sample(3.5).p, Vec2::new(0.24, 0.0));
        assert_eq!(s.sample(5.5).p, Vec2::new(-0.1, 0.2));
        assert_eq!(s.sample(7.5).p, Vec2::new(0.24, 0.0));
        assert_eq!(s.sample(100.0).p, Vec2::new(0.24, 0.0));
        assert_eq!(s.duration_s(), 9.0);
        assert_eq!(s.step_time_s(1), 5.0);
    }
}
