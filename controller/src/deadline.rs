//! Deadline compliance (the OROCOS `maxOverRun` idea): isolated misses are skipped and counted;
//! `max_consecutive` misses in a row, or more than `max_in_window` misses among the last
//! `window_cycles` cycles, latch a `deadline_fault`. A cycle counts as missed when its command
//! was late or when releases were skipped just before it: one hypervisor stall (3-6 ms on this
//! host, MACHINE-NOTES.md) is one miss, whatever the rate, so the defaults ride it out while a
//! loop that cannot keep up latches within a few cycles.

use armloop_rt::{Event, EventLog};

/// Largest sliding window supported (releases), so the history is a fixed array.
pub const MAX_WINDOW: usize = 4096;

/// The policy's limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeadlinePolicy {
    /// Misses in a row that latch the fault.
    pub max_consecutive: u32,
    /// Misses within the window that latch the fault (more than this).
    pub max_in_window: u32,
    /// Window length in releases (at most [`MAX_WINDOW`]).
    pub window_cycles: u32,
}

/// Tracks misses over a sliding window of releases, allocation-free.
#[derive(Debug, Clone)]
pub struct DeadlineWatch {
    policy: DeadlinePolicy,
    history: [bool; MAX_WINDOW],
    head: usize,
    filled: usize,
    in_window: u32,
    consecutive: u32,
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
            history: [false; MAX_WINDOW],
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

    fn push(&mut self, missed: bool) {
        let window = self.policy.window_cycles as usize;
        if self.filled == window {
            if self.history[self.head] {
                self.in_window -= 1;
            }
        } else {
            self.filled += 1;
        }
        self.history[self.head] = missed;
        if missed {
            self.in_window += 1;
            self.consecutive += 1;
        } else {
            self.consecutive = 0;
        }
        self.head = (self.head + 1) % window;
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
        self.push(missed || skipped > 0);
        if !self.fault {
            let reason = if self.consecutive >= self.policy.max_consecutive {
                Some((
                    "deadline misses in a row reached the limit",
                    self.consecutive,
                ))
            } else if self.in_window > self.policy.max_in_window {
                Some((
                    "too many deadline misses in the sliding window",
                    self.in_window,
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
                    value: f64::from(value),
                });
            }
        }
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
    fn one_stall_is_one_miss_but_a_loop_that_cannot_keep_up_latches() {
        let (mut w, mut ev) = (watch(), EventLog::with_capacity(4));
        // A 6 ms hypervisor stall at 1 kHz: one late cycle, then 5 releases skipped.
        assert!(!w.on_cycle(0, true, 0, &mut ev));
        assert!(
            !w.on_cycle(5, false, 1, &mut ev),
            "a single stall must not latch"
        );
        assert!(!w.on_cycle(0, false, 2, &mut ev));
        // Every cycle late: latched on the third.
        assert!(!w.on_cycle(1, false, 3, &mut ev));
        assert!(!w.on_cycle(1, false, 4, &mut ev));
        assert!(w.on_cycle(1, false, 5, &mut ev));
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
