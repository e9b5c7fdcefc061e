//! The virtual operator at the handle (000 Sec. 2.2 and 3): holds the handle (dead-man switch
//! closed), pushes with a scripted force magnitude in a direction chosen by a rule (along the
//! pointer the controller publishes, along the path tangent as an untrained user does,
//! against the path, or fixed), turns toward that direction with a first-order lag, releases
//! and re-grips at scripted times, and may push beyond the maximum allowable force.

use super::operator_config::{OperatorConfig, PushRule};
use arm_model::Vec2;
use scenarios::GuidedCircleConfig;
use std::f64::consts::PI;

/// What the hand does to the handle now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandleState {
    /// Force on the handle (N).
    pub force: Vec2,
    /// The dead-man switch is closed.
    pub gripped: bool,
}

/// The predefined path as the operator sees it (the circle drawn on the display).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathView {
    center: Vec2,
    ccw: bool,
}

impl PathView {
    /// The path of a `guided_circle` trajectory.
    pub fn new(c: &GuidedCircleConfig) -> Self {
        Self {
            center: Vec2::new(c.center[0], c.center[1]),
            ccw: c.counter_clockwise,
        }
    }

    /// The unit tangent, in the sense of travel, at the path point nearest `tip`.
    pub fn tangent(&self, tip: Vec2) -> Vec2 {
        let r = tip - self.center;
        let a = r[1].atan2(r[0]);
        let t = Vec2::new(-a.sin(), a.cos());
        if self.ccw {
            t
        } else {
            -t
        }
    }
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// The scripted person.
#[derive(Debug, Clone)]
pub struct VirtualOperator {
    cfg: OperatorConfig,
    path: PathView,
    angle: Option<f64>,
    last_pointer: Option<Vec2>,
}

impl VirtualOperator {
    /// The operator of `[plant.operator]` in front of `path`.
    pub fn new(cfg: &OperatorConfig, path: PathView) -> Self {
        Self {
            cfg: cfg.clone(),
            path,
            angle: cfg.initial_direction.map(|d| d[1].atan2(d[0])),
            last_pointer: None,
        }
    }

    /// The script.
    pub fn config(&self) -> &OperatorConfig {
        &self.cfg
    }

    /// The scripted force magnitude at `t` (N): linear between keyframes, held outside.
    pub fn magnitude(&self, t: f64) -> f64 {
        let k = &self.cfg.force_profile;
        let Some(first) = k.first() else { return 0.0 };
        if t <= first[0] {
            return first[1];
        }
        for w in k.windows(2) {
            let (a, b) = (w[0], w[1]);
            if t <= b[0] {
                return a[1] + (b[1] - a[1]) * (t - a[0]) / (b[0] - a[0]);
            }
        }
        k.last().map(|l| l[1]).unwrap_or(0.0)
    }

    /// The grip at `t`: (share of the scripted push applied, dead-man switch closed).
    pub fn grip(&self, t: f64) -> (f64, bool) {
        let ramp = self.cfg.release_ramp_s;
        for r in &self.cfg.releases {
            let (off, on) = (r[0], r[1]);
            if t < off {
                break;
            }
            if t < off + ramp {
                return (1.0 - (t - off) / ramp, true);
            }
            if t < on {
                return (0.0, false);
            }
            if t < on + ramp {
                return ((t - on) / ramp, true);
            }
        }
        (1.0, true)
    }

    fn rule_direction(&mut self, tip: Vec2, pointer: [f64; 2]) -> Vec2 {
        match self.cfg.push {
            PushRule::Pointer => {
                let p = Vec2::new(pointer[0], pointer[1]);
                if p.norm() > 0.5 {
                    self.last_pointer = Some(p.normalize());
                }
                self.last_pointer.unwrap_or_else(|| self.path.tangent(tip))
            }
            PushRule::Tangent => self.path.tangent(tip),
            PushRule::Against => -self.path.tangent(tip),
            PushRule::Fixed => {
                let d = self.cfg.fixed_direction.unwrap_or([1.0, 0.0]);
                let v = Vec2::new(d[0], d[1]);
                if v.norm() > 0.0 {
                    v.normalize()
                } else {
                    Vec2::new(1.0, 0.0)
                }
            }
        }
    }

    /// Advances the person by `dt` to time `t` (s): the handle tip is at `tip`, the display
    /// shows `pointer` (zero: no pointer).
    pub fn step(&mut self, t: f64, dt: f64, tip: Vec2, pointer: [f64; 2]) -> HandleState {
        let target = self.rule_direction(tip, pointer);
        let target_angle = target[1].atan2(target[0]);
        let tau = self.cfg.turn_time_constant_s;
        let angle = match self.angle {
            None => target_angle,
            Some(a) if tau > 0.0 => a + wrap(target_angle - a) * (1.0 - (-dt / tau).exp()),
            Some(_) => target_angle,
        };
        self.angle = Some(angle);
        let (share, gripped) = self.grip(t);
        let m = self.magnitude(t) * share;
        HandleState {
            force: Vec2::new(angle.cos(), angle.sin()) * m,
            gripped,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(push: PushRule) -> OperatorConfig {
        OperatorConfig {
            push,
            fixed_direction: Some([0.0, 2.0]),
            force_profile: vec![[0.0, 0.0], [1.0, 10.0], [5.0, 10.0], [6.0, 40.0]],
            releases: vec![[2.0, 3.0]],
            release_ramp_s: 0.2,
            turn_time_constant_s: 0.1,
            initial_direction: None,
        }
    }

    fn path() -> PathView {
        PathView::new(&GuidedCircleConfig {
            center: [0.6, 0.15],
            radius: 0.025,
            start_angle: 0.0,
            counter_clockwise: true,
        })
    }

    #[test]
    fn the_force_profile_is_linear_between_keyframes() {
        let o = VirtualOperator::new(&cfg(PushRule::Tangent), path());
        assert_eq!(o.magnitude(0.5), 5.0);
        assert_eq!(o.magnitude(3.0), 10.0);
        assert_eq!(o.magnitude(5.5), 25.0);
        assert_eq!(o.magnitude(9.0), 40.0);
    }

    #[test]
    fn a_release_ramps_the_push_down_before_the_switch_opens() {
        let o = VirtualOperator::new(&cfg(PushRule::Tangent), path());
        assert_eq!(o.grip(1.9), (1.0, true));
        let (s, g) = o.grip(2.1);
        assert!((s - 0.5).abs() < 1e-12 && g);
        assert_eq!(o.grip(2.5), (0.0, false));
        let (s, g) = o.grip(3.1);
        assert!((s - 0.5).abs() < 1e-12 && g);
        assert_eq!(o.grip(3.3), (1.0, true));
    }

    #[test]
    fn the_push_follows_its_rule_with_a_lag() {
        let tip = Vec2::new(0.625, 0.15);
        let mut o = VirtualOperator::new(&cfg(PushRule::Tangent), path());
        let h = o.step(1.0, 1e-3, tip, [0.0; 2]);
        assert!(
            (h.force - Vec2::new(0.0, 10.0)).norm() < 1e-9,
            "{:?}",
            h.force
        );
        let mut a = VirtualOperator::new(&cfg(PushRule::Against), path());
        assert!((a.step(1.0, 1e-3, tip, [0.0; 2]).force - Vec2::new(0.0, -10.0)).norm() < 1e-9);
        // Pointer: turns from the tangent (+y) toward the pointer (+x) with tau = 0.1 s.
        let mut p = VirtualOperator::new(&cfg(PushRule::Pointer), path());
        p.step(1.0, 1e-3, tip, [0.0; 2]);
        let mut h = p.step(1.0, 1e-3, tip, [1.0, 0.0]);
        for _ in 0..99 {
            h = p.step(1.0, 1e-3, tip, [1.0, 0.0]);
        }
        let angle = h.force[1].atan2(h.force[0]);
        assert!((angle - PI / 2.0 * (-1.0f64).exp()).abs() < 2e-3, "{angle}");
        let mut f = VirtualOperator::new(&cfg(PushRule::Fixed), path());
        assert!((f.step(1.0, 1e-3, tip, [1.0, 0.0]).force - Vec2::new(0.0, 10.0)).norm() < 1e-9);
    }
}
