//! Incremental encoder model: the angle a counter of `counts_per_rev` counts reports.

/// Quantizes a joint angle the way an incremental encoder with `counts_per_rev` counts per
/// revolution reports it (980 on the Micro-Box rig, 245 ppr × 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    resolution_rad: f64,
}

impl Encoder {
    /// An encoder of `counts_per_rev` counts per revolution.
    pub fn new(counts_per_rev: u32) -> Self {
        Self {
            resolution_rad: core::f64::consts::TAU / f64::from(counts_per_rev.max(1)),
        }
    }

    /// One count (rad).
    pub fn resolution_rad(&self) -> f64 {
        self.resolution_rad
    }

    /// The count for angle `q` (rad). ASSUMPTION: the count edges lie half a count either side
    /// of each reported angle (an unbiased rounding quantizer, zero at the homing position q = 0).
    pub fn count(&self, q: f64) -> i64 {
        (q / self.resolution_rad).round() as i64
    }

    /// The reported angle for `q` (rad): count × resolution.
    pub fn measure(&self, q: f64) -> f64 {
        self.count(q) as f64 * self.resolution_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn microbox_encoder_has_the_papers_resolution() {
        let e = Encoder::new(980);
        assert!((e.resolution_rad() - 6.411e-3).abs() < 1e-6);
    }

    #[test]
    fn the_quantization_error_is_at_most_half_a_count() {
        let e = Encoder::new(980);
        for i in -1000..1000 {
            let q = i as f64 * 1.234e-3;
            assert!((e.measure(q) - q).abs() <= e.resolution_rad() / 2.0 + 1e-15);
        }
        assert_eq!(e.count(0.0), 0);
        assert_eq!(e.count(e.resolution_rad() * 3.0), 3);
        assert_eq!(e.count(-e.resolution_rad() * 3.0), -3);
    }
}
