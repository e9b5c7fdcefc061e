//! Telemetry decimation: every frame, or about N frames a second chosen by the frames' own
//! release times (the arm's clock, not the bridge's), so the rate sent does not depend on
//! when the bridge happens to drain its subscriber.

/// How much telemetry the bridge sends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// Every frame the bridge receives.
    All,
    /// About this many frames a second (Hz, > 0).
    Hz(f64),
}

/// The default rate. ASSUMPTION (no datasheet; a choice): 100 Hz, ten times the local
/// monitor's 10 Hz redraw and far above the trajectories' bandwidth (the default ellipse is
/// 0.16 Hz), at 17.6 kB/s of telemetry per arm instead of 176 kB/s at 1 kHz, so a lab of rigs
/// fits a shared link. `--telemetry-hz all` sends every cycle (a recorder's choice).
pub const DEFAULT_RATE: Rate = Rate::Hz(100.0);

impl Rate {
    /// Parses `all` or a positive number of Hz.
    pub fn parse(s: &str) -> Option<Self> {
        if s == "all" {
            return Some(Self::All);
        }
        match s.parse::<f64>() {
            Ok(hz) if hz.is_finite() && hz > 0.0 => Some(Self::Hz(hz)),
            _ => None,
        }
    }

    /// `all` or the number, as the summary shows it.
    pub fn describe(self) -> String {
        match self {
            Self::All => "all".to_string(),
            Self::Hz(hz) => format!("{hz}"),
        }
    }
}

/// Chooses which frames of one arm to send.
#[derive(Debug, Clone)]
pub struct Decimator {
    /// Interval between frames sent (ns); 0 = every frame.
    interval_ns: u64,
    /// Release time from which the next frame is due (None before the first frame).
    next_due_ns: Option<u64>,
}

impl Decimator {
    pub fn new(rate: Rate) -> Self {
        let interval_ns = match rate {
            Rate::All => 0,
            Rate::Hz(hz) => (1e9 / hz).round() as u64,
        };
        Self {
            interval_ns,
            next_due_ns: None,
        }
    }

    /// True if the frame released at `release_ns` is to be sent. The schedule advances by one
    /// interval per frame sent, so the long-run rate is the one asked for (a loop slower than
    /// it sends every frame); after a gap longer than an interval (a stall, a restarted arm
    /// whose clock went back) it restarts from the frame at hand instead of catching up.
    pub fn take(&mut self, release_ns: u64) -> bool {
        if self.interval_ns == 0 {
            return true;
        }
        let iv = self.interval_ns;
        let from = match self.next_due_ns {
            None => release_ns,
            // Due: the schedule goes on, or restarts here if it is more than an interval behind.
            Some(due) if release_ns >= due => {
                if due.saturating_add(iv) > release_ns {
                    due
                } else {
                    release_ns
                }
            }
            // Far before the schedule: the arm's clock went back (a restarted controller).
            Some(due) if due - release_ns > iv => release_ns,
            Some(_) => return false,
        };
        self.next_due_ns = Some(from.saturating_add(iv));
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frames sent out of `seconds` of a loop at `loop_hz` with a release jitter pattern.
    fn sent(rate: Rate, loop_hz: f64, seconds: f64) -> usize {
        let period = (1e9 / loop_hz) as u64;
        let n = (seconds * loop_hz) as u64;
        let mut d = Decimator::new(rate);
        (0..n)
            // Releases are k T exactly; jitter does not matter, the release time is the schedule.
            .filter(|k| d.take(5_000_000_000 + k * period))
            .count()
    }

    #[test]
    fn n_hz_sends_about_n_frames_a_second() {
        for (hz, loop_hz) in [
            (100.0, 1000.0),
            (50.0, 1000.0),
            (7.0, 1000.0),
            (333.0, 10_000.0),
        ] {
            let got = sent(Rate::Hz(hz), loop_hz, 10.0);
            let want = hz * 10.0;
            assert!(
                (got as f64 - want).abs() <= 1.0,
                "{hz} Hz of a {loop_hz} Hz loop over 10 s: {got} frames, expected {want}"
            );
        }
    }

    #[test]
    fn all_and_a_rate_above_the_loop_send_every_frame() {
        assert_eq!(sent(Rate::All, 1000.0, 2.0), 2000);
        assert_eq!(sent(Rate::Hz(5000.0), 1000.0, 2.0), 2000);
    }

    #[test]
    fn a_gap_restarts_the_schedule_instead_of_bursting() {
        let mut d = Decimator::new(Rate::Hz(10.0));
        assert!(d.take(0));
        assert!(!d.take(50_000_000));
        assert!(d.take(100_000_000));
        // A 2 s stall: one frame at once, then 10 Hz again, no catch-up burst.
        assert!(d.take(2_100_000_000));
        assert!(!d.take(2_101_000_000));
        assert!(!d.take(2_150_000_000));
        assert!(d.take(2_200_000_000));
        // A clock that went back (a restarted controller): the next frame is sent.
        assert!(d.take(1_000));
        assert!(!d.take(2_000));
    }

    #[test]
    fn rates_parse() {
        assert_eq!(Rate::parse("all"), Some(Rate::All));
        assert_eq!(Rate::parse("20"), Some(Rate::Hz(20.0)));
        assert_eq!(Rate::parse("0.5"), Some(Rate::Hz(0.5)));
        for bad in ["0", "-1", "nan", "inf", "fast", ""] {
            assert_eq!(Rate::parse(bad), None, "{bad}");
        }
        assert_eq!(Rate::Hz(100.0).describe(), "100");
    }
}
