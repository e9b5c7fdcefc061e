//! CLOCK_MONOTONIC time and absolute-time sleeps, behind a small trait so that the offline
//! simulator and tests can drive the same loops with a simulated clock.

/// A monotonic nanosecond clock that can sleep until an absolute time.
pub trait Clock {
    /// Now, in nanoseconds.
    fn now_ns(&mut self) -> u64;
    /// Sleeps until `deadline_ns` (absolute). Returns early only on a signal.
    fn sleep_until_ns(&mut self, deadline_ns: u64);
}

/// The host's CLOCK_MONOTONIC with `clock_nanosleep(TIMER_ABSTIME)`: no drift, no syscall but the clock.
#[derive(Debug, Default, Clone, Copy)]
pub struct MonotonicClock;

impl MonotonicClock {
    /// CLOCK_MONOTONIC now, in nanoseconds (callable without an instance).
    pub fn now() -> u64 {
        clock_ns(libc::CLOCK_MONOTONIC)
    }
}

impl Clock for MonotonicClock {
    fn now_ns(&mut self) -> u64 {
        Self::now()
    }

    fn sleep_until_ns(&mut self, deadline_ns: u64) {
        sleep_until(deadline_ns);
    }
}

/// `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)` to `deadline_ns`; false if a signal cut
/// it short (the caller re-checks its stop flag).
fn sleep_until(deadline_ns: u64) -> bool {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / crate::NS_PER_S) as libc::time_t,
        tv_nsec: (deadline_ns % crate::NS_PER_S) as libc::c_long,
    };
    // SAFETY: plain syscall with a valid timespec; it returns the error number (EINTR on a
    // signal) instead of setting errno.
    let rc = unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            core::ptr::null_mut(),
        )
    };
    rc != libc::EINTR
}

/// CPU time the calling thread has used (ns, CLOCK_THREAD_CPUTIME_ID): read before and after
/// a loop, its share of the wall time is the loop's cost to its core.
pub fn thread_cpu_ns() -> u64 {
    clock_ns(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// `clock_gettime(id)` in nanoseconds.
fn clock_ns(id: libc::clockid_t) -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own; both clocks used here
    // (CLOCK_MONOTONIC, CLOCK_THREAD_CPUTIME_ID) exist on every Linux armloop runs on.
    unsafe {
        libc::clock_gettime(id, &mut ts);
    }
    ts.tv_sec as u64 * crate::NS_PER_S + ts.tv_nsec as u64
}

/// The host's CLOCK_MONOTONIC with the controller's way of waking at a release
/// (`[timing] wake`).
///
/// With no margin it is [`MonotonicClock`]: the whole wait is a `clock_nanosleep`, whose tail
/// is the host's timer and scheduler latency. With a margin it sleeps until `spin_ns` before
/// the deadline and polls CLOCK_MONOTONIC for the rest: a timer that fires up to the margin
/// late is hidden inside it, and what remains is the cost of reading the clock, at the price
/// of the spin's CPU time every period (`spin_ns / period` of a core, less what the sleep
/// itself is late by).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WakeClock {
    /// The spin margin (ns); 0 sleeps the whole wait.
    spin_ns: u64,
}

impl WakeClock {
    /// A clock that sleeps the whole wait (`wake = "sleep"`).
    pub const fn sleeping() -> Self {
        Self { spin_ns: 0 }
    }

    /// A clock that sleeps until `spin_ns` before each deadline, then spins
    /// (`wake = "sleep_spin"`). A margin of 0 is a sleeping clock.
    pub const fn sleep_then_spin(spin_ns: u64) -> Self {
        Self { spin_ns }
    }

    /// The spin margin (ns); 0 for a sleeping clock.
    pub const fn spin_ns(&self) -> u64 {
        self.spin_ns
    }
}

impl Clock for WakeClock {
    fn now_ns(&mut self) -> u64 {
        MonotonicClock::now()
    }

    fn sleep_until_ns(&mut self, deadline_ns: u64) {
        if self.spin_ns == 0 {
            sleep_until(deadline_ns);
            return;
        }
        // A signal cuts the sleep short: return at once, as a sleeping clock does, so the
        // caller sees its termination flag instead of spinning through the margin.
        if !sleep_until(deadline_ns.saturating_sub(self.spin_ns)) {
            return;
        }
        while MonotonicClock::now() < deadline_ns {
            core::hint::spin_loop();
        }
    }
}

/// A clock that only moves when slept on or advanced by hand: deterministic tests and lockstep simulation.
#[derive(Debug, Default, Clone, Copy)]
pub struct SimulatedClock {
    /// Current simulated time (ns).
    pub now_ns: u64,
}

impl SimulatedClock {
    /// Advances the clock by `dt_ns` (e.g. to model a late wake-up).
    pub fn advance(&mut self, dt_ns: u64) {
        self.now_ns += dt_ns;
    }
}

impl Clock for SimulatedClock {
    fn now_ns(&mut self) -> u64 {
        self.now_ns
    }

    fn sleep_until_ns(&mut self, deadline_ns: u64) {
        self.now_ns = self.now_ns.max(deadline_ns);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_clock_moves_forward_and_sleeps_to_absolute_time() {
        let mut c = MonotonicClock;
        let t0 = c.now_ns();
        c.sleep_until_ns(t0 + 2_000_000);
        assert!(c.now_ns() >= t0 + 2_000_000);
    }

    #[test]
    fn a_spinning_clock_wakes_at_the_deadline_and_spends_the_margin_on_the_cpu() {
        let mut c = WakeClock::sleep_then_spin(2_000_000);
        let cpu0 = thread_cpu_ns();
        let t0 = c.now_ns();
        c.sleep_until_ns(t0 + 3_000_000);
        let woke = c.now_ns();
        let cpu = thread_cpu_ns() - cpu0;
        assert!(woke >= t0 + 3_000_000, "woke before the deadline");
        // It spun through (most of) the 2 ms margin: a sleeping clock would use microseconds.
        // A host stall that takes the CPU away during the spin lowers this, hence the slack.
        assert!(cpu >= 500_000, "spun only {cpu} ns of CPU time");
        let mut sleeping = WakeClock::sleeping();
        let cpu0 = thread_cpu_ns();
        let t1 = sleeping.now_ns();
        sleeping.sleep_until_ns(t1 + 3_000_000);
        assert!(sleeping.now_ns() >= t1 + 3_000_000);
        assert!(thread_cpu_ns() - cpu0 < 500_000, "a sleeping clock spun");
    }

    #[test]
    fn simulated_clock_never_goes_back() {
        let mut c = SimulatedClock { now_ns: 100 };
        c.sleep_until_ns(50);
        assert_eq!(c.now_ns(), 100);
        c.sleep_until_ns(300);
        assert_eq!(c.now_ns(), 300);
    }
}
