//! Deadline compliance (the OROCOS `maxOverRun` idea), judged in time: every release of the
//! period counts, the cycle's own (missed when its command was late) and the releases skipped
//! just before it (they had passed while an earlier cycle ran). `max_consecutive` missed
//! releases in a row, or more than `max_in_window` among the last `window_cycles` releases,
//! latch a `deadline_fault`. The scenario gives these as times (`[safety.deadline]`, s) and
//! `controller::cycle::watchdog_config` turns them into releases at the loop's period, so a
//! stall of D seconds misses D seconds of releases and is judged the same at 100 Hz and 10 kHz.

use armloop_rt::{Event, EventLog};

/// Largest sliding window supported (releases), so the history is a fixed array.
pub const MAX_WINDOW: usize = scenarios::MAX_DEADLINE_WINDOW_RELEASES as usize;

const WORDS: usize = MAX_WINDOW / 64;

/// The policy's limits, in releases of the loop's period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeadlinePolicy {
    /// Missed releases in a row that latch the fault.
    pub max_consecutive: u32,
    /// Missed releases within the window that latch the fault (more than this).
    pub max_in_window: u32,
    /// Window length in releases (at most [`MAX_WINDOW`]).
    pub window_cycles: u32,
}

/// Tracks missed releases over a sliding window, allocation-free (one bit per release).
#[derive(Debug, Clone)]
pub struct DeadlineWatch {
    policy: DeadlinePolicy,
    history: [u64; WORDS],
    head: usize,
    filled: usize,
    in_window: u32,
    consecutive: u64,
    fault: bool,
}

impl DeadlineWatch {
    /// A watch with `policy` (the window is clamped to 1..=[`MAX_WINDOW`]).
    pub fn new(policy: DeadlinePolicy) -> Self {
        let window = (policy.window_cycles as usize).clamp(1, MAX_WINDOW) as u32;
        Self {
            policy: DeadlinePolicy {
                window_cycles: window,
                ..policy
            },
            history: [0; WORDS],
            head: 0,
            filled: 0,
            in_window: 0,
            consecutive: 0,
            fault: false,
        }
    }

    /// True once the fault latched.
    pub fn fault(&self) -> bool {
        self.fault
    }

    fn bit(&self, i: usize) -> bool {
        self.history[i / 64] & (1 << (i % 64)) != 0
    }

    fn set(&mut self, i: usize, on: bool) {
        if on {
            self.history[i / 64] |= 1 << (i % 64);
        } else {
            self.history[i / 64] &= !(1 << (i % 64));
        }
    }

    fn push(&mut self, missed: bool) {
        let window = self.policy.window_cycles as usize;
        if self.filled == window {
            if self.bit(self.head) {
                self.in_window -= 1;
            }
        } else {
            self.filled += 1;
        }
        self.set(self.head, missed);
        if missed {
            self.in_window += 1;
            self.consecutive += 1;
        } else {
            self.consecutive = 0;
        }
        self.head = (self.head + 1) % window;
    }

    /// `n` missed releases at once: at most one window's worth is written (older ones would
    /// leave the window anyway), so a long pause costs a bounded time.
    fn push_missed(&mut self, n: u64) {
        let window = self.policy.window_cycles as u64;
        let written = n.min(window);
        for _ in 0..written {
            self.push(true);
        }
        self.consecutive += n - written;
    }

    fn judge(&mut self, now_ns: u64, events: &mut EventLog) {
        if self.fault {
            return;
        }
        let reason = if self.consecutive >= u64::from(self.policy.max_consecutive) {
            Some((
                "missed releases in a row reached max_late_s",
                self.consecutive as f64,
            ))
        } else if self.in_window > self.policy.max_in_window {
            Some((
                "missed releases in the sliding window above max_late_in_window_s",
                f64::from(self.in_window),
            ))
        } else {
            None
        };
        if let Some((reason, value)) = reason {
            self.fault = true;
            events.push(Event {
                t_ns: now_ns,
                source: armloop_rt::EventSource::Controller,
                kind: armloop_rt::Fault::DeadlineFault.into(),
                reason,
                value,
            });
        }
    }

    /// Takes one cycle: `skipped` releases that passed unrun before it, and whether it missed
    /// its own deadline. Returns true if the fault latched now or earlier.
    pub fn on_cycle(
        &mut self,
        skipped: u64,
        missed: bool,
        now_ns: u64,
        events: &mut EventLog,
    ) -> bool {
        if skipped > 0 {
            self.push_missed(skipped);
            // Judged before this cycle's own release: an on-time cycle after a long stall
            // must not hide the stall.
            self.judge(now_ns, events);
        }
        self.push(missed);
        self.judge(now_ns, events);
        self.fault
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn watch() -> DeadlineWatch {
        DeadlineWatch::new(DeadlinePolicy {
            max_consecutive: 3,
            max_in_window: 5,
            window_cycles: 100,
        })
    }

    #[test]
    fn isolated_misses_are_tolerated() {
        let (mut w, mut ev) = (watch(), EventLog::with_capacity(4));
        for k in 0..10_000u64 {
            // one miss every 50 cycles: 2 in any window of 100
            assert!(!w.on_cycle(0, k % 50 == 0, k, &mut ev));
        }
        assert!(ev.events().is_empty());
    }

    #[test]
    fn misses_in_a_row_latch() {
        let (mut w, mut ev) = (watch(), EventLog::with_capacity(4));
        w.on_cycle(0, true, 1, &mut ev);
        w.on_cycle(0, true, 2, &mut ev);
        assert!(!w.fault());
        assert!(w.on_cycle(0, true, 3, &mut ev));
        assert_eq!(ev.events()[0].kind, "deadline_fault");
        assert!(w.on_cycle(0, false, 4, &mut ev), "latched");
        assert_eq!(ev.events().len(), 1);
    }

    #[test]
    fn skipped_releases_count_as_missed_time() {
        let (mut w, mut ev) = (watch(), EventLog::with_capacity(4));
        // A stall of one late cycle and one skipped release: 2 in a row, below 3.
        assert!(!w.on_cycle(0, true, 0, &mut ev));
        assert!(!w.on_cycle(1, false, 1, &mut ev));
        // A stall of 3 skipped releases latches even though the cycle after it is on time.
        assert!(w.on_cycle(3, false, 2, &mut ev));
    }

    #[test]
    fn a_pause_longer_than_the_window_is_bounded_and_latches() {
        let (mut w, mut ev) = (watch(), EventLog::with_capacity(4));
        assert!(w.on_cycle(u64::MAX / 2, false, 0, &mut ev));
    }

    #[test]
    fn the_window_forgets_old_misses() {
        let (mut w, mut ev) = (watch(), EventLog::with_capacity(4));
        for k in 0..5 {
            w.on_cycle(0, true, k, &mut ev);
            w.on_cycle(0, false, k, &mut ev);
        }
        for k in 0..100 {
            w.on_cycle(0, false, k, &mut ev);
        }
        // 5 old misses left the window: 5 new ones do not exceed 5.
        for k in 0..5 {
            w.on_cycle(0, true, k, &mut ev);
            w.on_cycle(0, false, k, &mut ev);
        }
        assert!(!w.fault());
        w.on_cycle(0, true, 0, &mut ev);
        assert!(w.fault(), "6 in the window");
    }
}
