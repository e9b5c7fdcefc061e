//! The Matsuoka two-neuron oscillator (001's "internally generated trajectory"), standard form
//! of Matsuoka (1985) in the notation of SEEDS-SPEC §2.2 (errata 001-15, 001-16):
//!   tau1 x1' = c − x1 − beta v1 − a [x2]+,   tau2 v1' = [x1]+ − v1,
//!   tau1 x2' = c − x2 − beta v2 − a [x1]+,   tau2 v2' = [x2]+ − v2,
//!   y_out = [x1]+ − [x2]+   (free-running: sensory feedback h = 0).
//! Integrated with classical RK4 at a fixed step, so the output at a time t is the same
//! whatever the controller's period.

use crate::joint_reference::JointRef;
use arm_model::Vec2;
use scenarios::MatsuokaConfig;

/// The oscillator and its mapping to a joint reference q_d = center + gain y_out.
#[derive(Debug, Clone, PartialEq)]
pub struct Matsuoka {
    tau1: f64,
    tau2: f64,
    beta: f64,
    a: f64,
    c: f64,
    x0: [f64; 4],
    center: Vec2,
    gain: Vec2,
    step_s: f64,
    /// Length of one run (s).
    pub duration_s: f64,
    state: [f64; 4],
    steps: u64,
}

fn pos(x: f64) -> f64 {
    x.max(0.0)
}

impl Matsuoka {
    /// From the scenario's settings (`center` already in frame A).
    pub fn from_config(m: &MatsuokaConfig) -> Self {
        Self {
            tau1: m.tau1,
            tau2: m.tau2,
            beta: m.beta,
            a: m.inhibition,
            c: m.c,
            x0: m.x0,
            center: Vec2::new(m.center[0], m.center[1]),
            gain: Vec2::new(m.gain[0], m.gain[1]),
            step_s: m.step_s,
            duration_s: m.duration_s,
            state: m.x0,
            steps: 0,
        }
    }

    fn rhs(&self, s: [f64; 4]) -> [f64; 4] {
        let [x1, v1, x2, v2] = s;
        [
            (self.c - x1 - self.beta * v1 - self.a * pos(x2)) / self.tau1,
            (pos(x1) - v1) / self.tau2,
            (self.c - x2 - self.beta * v2 - self.a * pos(x1)) / self.tau1,
            (pos(x2) - v2) / self.tau2,
        ]
    }

    fn rk4(&mut self) {
        let h = self.step_s;
        let s = self.state;
        let add = |a: [f64; 4], k: [f64; 4], f: f64| {
            [
                a[0] + f * k[0],
                a[1] + f * k[1],
                a[2] + f * k[2],
                a[3] + f * k[3],
            ]
        };
        let k1 = self.rhs(s);
        let k2 = self.rhs(add(s, k1, 0.5 * h));
        let k3 = self.rhs(add(s, k2, 0.5 * h));
        let k4 = self.rhs(add(s, k3, h));
        for i in 0..4 {
            self.state[i] = s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }

    /// y_out = [x1]+ − [x2]+ of the current state.
    pub fn y_out(&self) -> f64 {
        pos(self.state[0]) - pos(self.state[2])
    }

    /// The oscillator state (x1, v1, x2, v2).
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    /// Advances the oscillator to `t` (s) (restarting from x0 if `t` lies before its time) and
    /// returns the joint reference there. q_d'' is zero: y_out is only piecewise smooth
    /// (SEEDS-SPEC §2.2), and the PD law uses no feed-forward.
    pub fn sample(&mut self, t: f64) -> JointRef {
        let target = (t.max(0.0) / self.step_s).round() as u64;
        if target < self.steps {
            self.state = self.x0;
            self.steps = 0;
        }
        while self.steps < target {
            self.rk4();
            self.steps += 1;
        }
        let d = self.rhs(self.state);
        let dy = if self.state[0] > 0.0 { d[0] } else { 0.0 }
            - if self.state[2] > 0.0 { d[2] } else { 0.0 };
        let y = self.y_out();
        JointRef {
            q: self.center + self.gain * y,
            dq: self.gain * dy,
            ddq: Vec2::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s1() -> Matsuoka {
        Matsuoka::from_config(&MatsuokaConfig {
            tau1: 0.1,
            tau2: 0.2,
            beta: 2.5,
            inhibition: 2.5,
            c: 1.0,
            x0: [0.1, 0.0, 0.0, 0.0],
            center: [0.0, 0.0],
            center_frame: scenarios::AngleFrame::A,
            gain: [1.0, 0.0],
            step_s: 1e-4,
            duration_s: 40.0,
        })
    }

    /// Frequency and amplitude of y_out over [t0, t1] (upward zero crossings, half peak-to-peak).
    fn measure(m: &mut Matsuoka, t0: f64, t1: f64) -> (f64, f64) {
        let dt = 1e-3;
        let (mut prev, mut ups, mut lo, mut hi) = (0.0, Vec::new(), f64::MAX, f64::MIN);
        let n = ((t1 - t0) / dt) as usize;
        for i in 0..=n {
            let t = t0 + i as f64 * dt;
            let y = m.sample(t).q[0];
            lo = lo.min(y);
            hi = hi.max(y);
            if i > 0 && prev < 0.0 && y >= 0.0 {
                ups.push(t - dt * y / (y - prev));
            }
            prev = y;
        }
        let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
        (1.0 / period, 0.5 * (hi - lo))
    }

    #[test]
    fn set_s1_oscillates_at_the_specs_1_121_hz_with_amplitude_0_480() {
        let mut m = s1();
        m.sample(20.0);
        let (f, a) = measure(&mut m, 20.0, 40.0);
        assert!((f - 1.121).abs() < 0.01, "{f}");
        assert!((a - 0.480).abs() < 0.005, "{a}");
    }

    #[test]
    fn sampling_backwards_restarts_and_repeats_exactly() {
        let mut m = s1();
        let a = m.sample(3.21).q;
        m.sample(5.0);
        let b = m.sample(3.21).q;
        assert_eq!(a, b);
    }

    #[test]
    fn gamma_too_small_decays_to_the_equilibrium() {
        // SEEDS-SPEC §2.2 set N1: inhibition 1.2 < 1 + tau1/tau2 = 1.5, no oscillation.
        let mut m = s1();
        m.a = 1.2;
        m.sample(30.0);
        let (_, a) = {
            let mut lo = f64::MAX;
            let mut hi = f64::MIN;
            for i in 0..2000 {
                let y = m.sample(30.0 + i as f64 * 1e-3).q[0];
                lo = lo.min(y);
                hi = hi.max(y);
            }
            (0.0, 0.5 * (hi - lo))
        };
        assert!(a < 1e-4, "{a}");
    }
}
