//! Counting what the lossy telemetry channel did not deliver to this monitor: a gap in the
//! frames' sequence numbers (the controller numbers every cycle it runs) is a frame missed;
//! a jump of the cycle index beyond the sequence step is a release the controller itself
//! skipped (no frame was ever sent for it), counted apart. Through a bridge, a sequence gap
//! is mostly a frame the bridge's decimation did not send (`not_sent`); the frames the bridge
//! itself lost come with each batch and are the ones counted missed.

/// Telemetry frames seen and missed, and releases the controller skipped, for one arm.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GapCounter {
    last: Option<(u64, u64)>,
    /// Frames received.
    pub seen: u64,
    /// Frames the channel dropped before this monitor took them (sequence gaps).
    pub missed: u64,
    /// Releases the controller skipped (cycle-index jumps with no sequence gap).
    pub skipped: u64,
    /// Times the sequence went backwards (a new controller for the arm): counting restarts.
    pub restarts: u64,
    /// Through a bridge: sequence gaps the bridge did not report lost (its decimation, or a
    /// batch this viewer's queue dropped).
    pub not_sent: u64,
}

impl GapCounter {
    /// Takes one received frame's header sequence number and cycle index.
    pub fn observe(&mut self, sequence: u64, cycle: u64) {
        self.seen += 1;
        match self.last {
            Some((seq, cyc)) if sequence > seq => {
                let ds = sequence - seq;
                self.missed += ds - 1;
                self.skipped += cycle.saturating_sub(cyc).saturating_sub(ds);
            }
            Some(_) => self.restarts += 1,
            None => {}
        }
        self.last = Some((sequence, cycle));
    }

    /// Takes one frame received through a bridge: its sequence gaps count as `not_sent`, the
    /// bridge's own losses come through [`GapCounter::add_lost`].
    pub fn observe_remote(&mut self, sequence: u64, cycle: u64) {
        let missed = self.missed;
        self.observe(sequence, cycle);
        self.not_sent += self.missed - missed;
        self.missed = missed;
    }

    /// Takes `lost` frames a bridge reported lost before it could send them.
    pub fn add_lost(&mut self, lost: u64) {
        self.missed += lost;
        self.not_sent = self.not_sent.saturating_sub(lost);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn through_a_bridge_gaps_are_not_sent_unless_the_bridge_lost_them() {
        let mut g = GapCounter::default();
        // Every 10th frame sent; then a batch reporting 10 frames lost.
        for k in 0..5u64 {
            g.observe_remote(10 * k + 1, 10 * k);
        }
        assert_eq!((g.seen, g.missed, g.not_sent, g.skipped), (5, 0, 36, 0));
        // The next frame is 20 on: of the 19 in between, the bridge lost 10 (its batch says
        // so, before the frames) and its decimation left out 9.
        g.add_lost(10);
        g.observe_remote(61, 60);
        assert_eq!((g.missed, g.not_sent), (10, 36 + 9));
    }

    #[test]
    fn sequence_gaps_are_missed_frames_and_cycle_jumps_are_skipped_releases() {
        let mut g = GapCounter::default();
        g.observe(1, 0);
        g.observe(2, 1);
        // Frames 3 and 4 lost on the channel.
        g.observe(5, 4);
        // No frame lost, but the controller skipped 2 releases (cycle 5 and 6).
        g.observe(6, 7);
        // Both at once: frame 7 lost, and one release skipped.
        g.observe(8, 10);
        assert_eq!(
            (g.seen, g.missed, g.skipped, g.restarts),
            (5, 3, 3, 0),
            "{g:?}"
        );
    }

    #[test]
    fn a_restarted_controller_starts_the_count_anew_without_a_false_gap() {
        let mut g = GapCounter::default();
        g.observe(100, 99);
        g.observe(1, 0);
        g.observe(2, 1);
        assert_eq!((g.seen, g.missed, g.skipped, g.restarts), (3, 0, 0, 1));
    }
}
