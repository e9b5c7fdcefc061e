//! The hard-periodic schedule: release k = t0 + k T, missed releases skipped and counted,
//! never caught up in a burst (DESIGN.md "Timing contract").

use crate::clock::Clock;
use crate::error::RtError;

/// One release of the periodic loop, as it happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Release {
    /// Index k of this release.
    pub index: u64,
    /// Scheduled release time t0 + k T (ns).
    pub release_ns: u64,
    /// Time the thread resumed (ns).
    pub woke_ns: u64,
    /// Releases skipped just before this one because they had already passed.
    pub skipped: u64,
}

impl Release {
    /// Wake-up latency: resumed − release (ns).
    pub fn wakeup_latency_ns(&self) -> u64 {
        self.woke_ns.saturating_sub(self.release_ns)
    }
}

/// An absolute-time periodic schedule.
#[derive(Debug, Clone)]
pub struct Ticker {
    t0_ns: u64,
    period_ns: u64,
    next_index: u64,
    skipped_total: u64,
}

impl Ticker {
    /// A schedule whose release 0 is at `t0_ns`.
    pub fn new(t0_ns: u64, period_ns: u64) -> Result<Self, RtError> {
        if period_ns == 0 {
            return Err(RtError::ZeroPeriod);
        }
        Ok(Self {
            t0_ns,
            period_ns,
            next_index: 0,
            skipped_total: 0,
        })
    }

    /// Release 0 (ns).
    pub fn t0_ns(&self) -> u64 {
        self.t0_ns
    }

    /// The period (ns).
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Releases skipped so far.
    pub fn skipped_total(&self) -> u64 {
        self.skipped_total
    }

    /// Time of release `k` (ns).
    pub fn release_time(&self, k: u64) -> u64 {
        self.t0_ns + k * self.period_ns
    }

    /// Sleeps until the next release that has not yet passed and returns it. Releases that
    /// passed while the previous cycle ran are skipped and counted, not run late in a burst.
    /// Returns `None` if the sleep was cut short (a signal): the caller checks its stop flag.
    pub fn wait_next<C: Clock>(&mut self, clock: &mut C) -> Option<Release> {
        let now = clock.now_ns();
        let mut index = self.next_index;
        let mut skipped = 0;
        if index > 0 && now > self.release_time(index) {
            // DESIGN.md: a skipped release is one that had already passed when the previous cycle ended.
            let late_index = (now - self.t0_ns) / self.period_ns + 1;
            skipped = late_index - index;
            index = late_index;
        }
        let release_ns = self.release_time(index);
        clock.sleep_until_ns(release_ns);
        let woke_ns = clock.now_ns();
        if woke_ns < release_ns {
            return None;
        }
        self.skipped_total += skipped;
        self.next_index = index + 1;
        Some(Release {
            index,
            release_ns,
            woke_ns,
            skipped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clock::SimulatedClock;

    #[test]
    fn zero_period_is_refused() {
        assert!(Ticker::new(0, 0).is_err());
    }

    #[test]
    fn on_time_cycles_release_every_period() {
        let mut clock = SimulatedClock { now_ns: 0 };
        let mut t = Ticker::new(1_000, 1_000).unwrap();
        for k in 0..5 {
            let r = t.wait_next(&mut clock).unwrap();
            assert_eq!(r.index, k);
            assert_eq!(r.release_ns, 1_000 + k * 1_000);
            assert_eq!(r.skipped, 0);
            clock.advance(100); // the cycle's work
        }
    }

    #[test]
    fn a_long_cycle_skips_the_passed_releases_instead_of_bursting() {
        let mut clock = SimulatedClock { now_ns: 0 };
        let mut t = Ticker::new(0, 1_000).unwrap();
        let r0 = t.wait_next(&mut clock).unwrap();
        assert_eq!(r0.index, 0);
        clock.advance(4_500); // a 4.5 ms hypervisor outlier inside cycle 0
        let r = t.wait_next(&mut clock).unwrap();
        assert_eq!(r.index, 5, "releases 1..=4 have passed and are skipped");
        assert_eq!(r.skipped, 4);
        assert_eq!(t.skipped_total(), 4);
        let r = t.wait_next(&mut clock).unwrap();
        assert_eq!(r.index, 6);
        assert_eq!(r.skipped, 0);
    }

    #[test]
    fn a_late_wake_up_is_latency_not_a_skip() {
        let mut clock = SimulatedClock { now_ns: 0 };
        let mut t = Ticker::new(0, 1_000).unwrap();
        t.wait_next(&mut clock).unwrap();
        clock.advance(900);
        let r = t.wait_next(&mut clock).unwrap();
        assert_eq!((r.index, r.skipped), (1, 0));
    }
}
