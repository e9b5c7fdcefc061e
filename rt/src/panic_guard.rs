//! Panic safety of both daemons (finding 7): a process-wide panic hook that turns a panic on
//! ANY thread into the daemon's termination flag, so the real-time loop stops on its next
//! cycle and leaves through its safe-stop path (the plant brakes its hardware, the controller
//! sends BRAKE), and the daemon can tell afterwards that it is exiting because of a panic.
//!
//! Why a hook and not only `Drop`: a panic on the loop thread unwinds through the loop's
//! owners (the driver core safe-stops in `Drop`), but a panic on another thread (the peer
//! watch, the telemetry writer) ends only that thread, and the loop would run on without it:
//! a plant that no longer sees its controller's death, a controller that no longer records.
//!
//! Unwinding is what makes `Drop` run: neither workspace profile sets `panic = "abort"`.
//! The hook is installed once at start-up (its one allocation); on the normal path it costs
//! nothing. When it runs on a real-time thread it first ends that thread's real-time section,
//! so that formatting the message and unwinding are not taken for a real-time allocation (which
//! `ARMLOOP_ABORT_ON_RT_ALLOC` would turn into an abort, skipping every safe stop).

use crate::alloc_guard::RtSection;
use crate::clock::MonotonicClock;
use crate::signals::TerminationFlag;
use std::sync::atomic::{AtomicBool, Ordering};

static PANICKED: AtomicBool = AtomicBool::new(false);

/// Installs the hook: on a panic on any thread, mark the process as panicked, raise `stop`,
/// print one line `<daemon>: panicked at <t> ns (CLOCK_MONOTONIC) in thread '<name>': <message>`
/// (the time lets a test bound the other side's reaction), then Rust's default message.
pub fn install_panic_guard(daemon: &'static str, stop: &TerminationFlag) {
    let stop = stop.clone();
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        // Entering and dropping a section clears this thread's real-time mark (see above).
        drop(RtSection::enter());
        PANICKED.store(true, Ordering::SeqCst);
        stop.raise();
        let now = MonotonicClock::now();
        let thread = std::thread::current();
        eprintln!(
            "{daemon}: panicked at {now} ns (CLOCK_MONOTONIC) in thread '{}': {}; stopping safely",
            thread.name().unwrap_or("unnamed"),
            panic_message(info.payload())
        );
        previous(info);
    }));
}

/// True once any thread of this process panicked (after [`install_panic_guard`]).
pub fn panicked() -> bool {
    PANICKED.load(Ordering::SeqCst)
}

/// The message of a caught panic's payload (`&str` or `String`; anything else is unnamed).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic with a non-text payload".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_on_another_thread_raises_the_flag() {
        let stop = TerminationFlag::detached();
        install_panic_guard("test", &stop);
        assert!(!stop.is_raised());
        let joined = std::thread::spawn(|| panic!("deliberate panic on a side thread")).join();
        assert!(joined.is_err());
        assert!(stop.is_raised(), "the loop's flag was not raised");
        assert!(panicked());
        let _ = std::panic::take_hook();
    }
}
