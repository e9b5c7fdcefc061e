//! The handle monitor of 000 Sec. 3 and 7: the dead-man switch, the minimum force F_u,min
//! below which nothing moves, and the maximum allowable force above which an alarm is
//! raised. It reports each transition once, as an event kind for the controller's EventLog;
//! a force must come back by `band` past its threshold before the same event can repeat
//! (so sensor noise at the threshold does not flood the log).

/// Transitions seen this cycle (each true once, on the edge).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HandleEvents {
    /// The dead-man switch opened.
    pub deadman_released: bool,
    /// |F_u| fell below F_u,min with the handle held.
    pub force_below_min: bool,
    /// |F_u| rose above the maximum allowable force.
    pub force_over_max: bool,
}

/// Watches the handle.
#[derive(Debug, Clone, PartialEq)]
pub struct HandleMonitor {
    f_min: f64,
    f_alarm: f64,
    band: f64,
    closed: bool,
    below: bool,
    over: bool,
    /// Cycles spent above the maximum allowable force.
    pub over_max_cycles: u64,
}

impl HandleMonitor {
    /// A monitor with F_u,min, the alarm force and the re-arm band (N); the handle counts as
    /// released and unloaded until seen otherwise.
    pub fn new(f_min: f64, f_alarm: f64, band: f64) -> Self {
        Self {
            f_min,
            f_alarm,
            band: band.max(0.0),
            closed: false,
            below: true,
            over: false,
            over_max_cycles: 0,
        }
    }

    /// Whether |F_u| is above the alarm force now.
    pub fn alarm(&self) -> bool {
        self.over
    }

    /// One cycle with the switch state and |F_u| (N).
    pub fn update(&mut self, deadman_closed: bool, force: f64) -> HandleEvents {
        let below = if self.below {
            force.is_nan() || force < self.f_min + self.band
        } else {
            force.is_nan() || force < self.f_min
        };
        let over = if self.over {
            force > self.f_alarm - self.band
        } else {
            force > self.f_alarm
        };
        let ev = HandleEvents {
            deadman_released: self.closed && !deadman_closed,
            force_below_min: deadman_closed && below && !self.below,
            force_over_max: over && !self.over,
        };
        self.closed = deadman_closed;
        self.below = below;
        self.over = over;
        if over {
            self.over_max_cycles += 1;
        }
        ev
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_transition_is_reported_once() {
        let mut m = HandleMonitor::new(5.0, 30.0, 1.0);
        assert_eq!(m.update(true, 10.0), HandleEvents::default());
        assert!(m.update(true, 31.0).force_over_max);
        assert_eq!(m.update(true, 35.0), HandleEvents::default());
        assert!(m.alarm());
        assert_eq!(
            m.update(true, 29.5),
            HandleEvents::default(),
            "still over: within the band"
        );
        assert!(!m.update(true, 20.0).force_over_max);
        assert!(m.update(true, 4.0).force_below_min);
        assert_eq!(m.update(true, 3.0), HandleEvents::default());
        // Noise around F_u,min does not repeat the event until |F_u| came back above 6 N.
        assert_eq!(m.update(true, 5.5), HandleEvents::default());
        assert_eq!(m.update(true, 4.9), HandleEvents::default());
        m.update(true, 10.0);
        assert!(m.update(false, 0.0).deadman_released);
        assert_eq!(m.update(false, 0.0), HandleEvents::default());
        assert_eq!(m.over_max_cycles, 3);
    }
}
