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
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes into the timespec we own; CLOCK_MONOTONIC always exists on Linux.
        unsafe {
            libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
        }
        ts.tv_sec as u64 * crate::NS_PER_S + ts.tv_nsec as u64
    }
}

impl Clock for MonotonicClock {
    fn now_ns(&mut self) -> u64 {
        Self::now()
    }

    fn sleep_until_ns(&mut self, deadline_ns: u64) {
        let ts = libc::timespec {
            tv_sec: (deadline_ns / crate::NS_PER_S) as libc::time_t,
            tv_nsec: (deadline_ns % crate::NS_PER_S) as libc::c_long,
        };
        // SAFETY: plain syscall with a valid timespec; EINTR returns early and the caller re-checks.
        unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                core::ptr::null_mut(),
            );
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
    fn simulated_clock_never_goes_back() {
        let mut c = SimulatedClock { now_ns: 100 };
        c.sleep_until_ns(50);
        assert_eq!(c.now_ns(), 100);
        c.sleep_until_ns(300);
        assert_eq!(c.now_ns(), 300);
    }
}
