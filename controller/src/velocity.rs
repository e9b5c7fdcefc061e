//! Joint-velocity estimators for quantized encoders (SEEDS-SPEC §3.3), chosen by the scenario.

use arm_model::Vec2;
use scenarios::VelocityEstimatorConfig;

/// A velocity estimator fed one encoder sample per new sensor frame.
#[derive(Debug, Clone)]
pub struct VelocityEstimator {
    kind: VelocityEstimatorConfig,
    last_q: Option<Vec2>,
    estimate: Vec2,
    /// The observer's angle estimate (rad).
    q_hat: Vec2,
}

impl VelocityEstimator {
    /// The estimator a scenario names.
    pub fn new(kind: &VelocityEstimatorConfig) -> Self {
        Self {
            kind: kind.clone(),
            last_q: None,
            estimate: Vec2::zeros(),
            q_hat: Vec2::zeros(),
        }
    }

    /// Which estimator this is, for reports.
    pub fn describe(&self) -> String {
        self.kind.describe()
    }

    /// Takes a new sample `q` taken `dt` seconds after the previous one (and the plant's
    /// measured velocity, if it has one) and returns the estimate.
    pub fn step(&mut self, q: Vec2, measured: Option<Vec2>, dt: f64) -> Vec2 {
        let raw = match self.last_q {
            Some(prev) if dt > 0.0 => (q - prev) / dt,
            _ => Vec2::zeros(),
        };
        if self.last_q.is_none() {
            self.q_hat = q;
        }
        self.last_q = Some(q);
        self.estimate = match self.kind {
            VelocityEstimatorConfig::BackwardDifference => raw,
            VelocityEstimatorConfig::FilteredDifference { cutoff_hz } => {
                // First-order low-pass, exact discretization: alpha = 1 − exp(−2 pi f_c dt).
                let alpha = 1.0 - (-core::f64::consts::TAU * cutoff_hz * dt).exp();
                self.estimate + alpha * (raw - self.estimate)
            }
            VelocityEstimatorConfig::Measured => measured.unwrap_or(raw),
            VelocityEstimatorConfig::Observer { bandwidth_hz } => {
                // Tracking observer, both poles at -w (semi-implicit Euler over dt):
                // q_hat' = v_hat + 2 w (q − q_hat), v_hat' = w^2 (q − q_hat).
                let w = core::f64::consts::TAU * bandwidth_hz;
                let e = q - self.q_hat;
                self.q_hat += dt * (self.estimate + 2.0 * w * e);
                self.estimate + dt * w * w * e
            }
        };
        self.estimate
    }

    /// The latest estimate (held when no new sample arrived).
    pub fn estimate(&self) -> Vec2 {
        self.estimate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backward_difference_of_a_ramp_is_its_slope() {
        let mut e = VelocityEstimator::new(&VelocityEstimatorConfig::BackwardDifference);
        e.step(Vec2::new(0.0, 1.0), None, 1e-3);
        let v = e.step(Vec2::new(0.002, 0.999), None, 1e-3);
        assert!((v - Vec2::new(2.0, -1.0)).norm() < 1e-9);
    }

    #[test]
    fn the_observer_converges_to_the_slope_of_a_ramp() {
        let mut e =
            VelocityEstimator::new(&VelocityEstimatorConfig::Observer { bandwidth_hz: 20.0 });
        for k in 0..2000 {
            e.step(
                Vec2::new(k as f64 * 1e-3 * 0.7, -(k as f64) * 1e-3),
                None,
                1e-3,
            );
        }
        assert!(
            (e.estimate() - Vec2::new(0.7, -1.0)).norm() < 1e-6,
            "{:?}",
            e.estimate()
        );
    }

    #[test]
    fn the_filtered_difference_converges_to_the_slope_and_smooths_a_count() {
        let cfg = VelocityEstimatorConfig::FilteredDifference { cutoff_hz: 30.0 };
        let mut e = VelocityEstimator::new(&cfg);
        for k in 0..1000 {
            e.step(Vec2::new(k as f64 * 1e-3, 0.0), None, 1e-3);
        }
        assert!((e.estimate()[0] - 1.0).abs() < 1e-6);
        // One encoder count of 6.4e-3 rad in 1 ms: the raw difference jumps 6.4 rad/s,
        // the filter moves by only alpha of that.
        let mut f = VelocityEstimator::new(&cfg);
        f.step(Vec2::zeros(), None, 1e-3);
        let v = f.step(Vec2::new(6.4e-3, 0.0), None, 1e-3);
        assert!(v[0] > 0.0 && v[0] < 1.2, "{v:?}");
    }
}
