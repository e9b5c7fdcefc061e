//! SIGKILL a process and record when the kernel reports it gone: a test that bounds how soon
//! a daemon notices its peer's death measures from the moment that death became observable,
//! not from the kill. Between the two the kernel tears the killed process down (its threads,
//! its locked memory, its mappings), which takes milliseconds on a VM and is no daemon's doing
//! (the figures measured with this witness are in README "Safety", `sensor_stale`).

use std::sync::mpsc;
use std::thread::JoinHandle;

/// A process killed with SIGKILL, and the thread waiting for its exit.
pub struct KilledPeer {
    /// CLOCK_MONOTONIC (ns) just before `kill(2)`.
    pub killed_ns: u64,
    exit: JoinHandle<Option<u64>>,
}

/// SIGKILLs `pid` after a helper thread has opened a pidfd on it and is about to wait on it.
/// The helper runs at SCHED_FIFO 1 where allowed (root), so that the time it records is the
/// kernel's exit notification, not a fair-scheduler delay on a busy host; it is below every
/// daemon's loop priority and runs for microseconds.
pub fn sigkill_and_witness_exit(pid: u32) -> KilledPeer {
    let (ready_tx, ready_rx) = mpsc::channel();
    let exit = std::thread::spawn(move || {
        // SAFETY: sched_setscheduler on the calling thread with a valid parameter; a failure
        // (not root) leaves SCHED_OTHER, which only makes the recorded exit later.
        unsafe {
            let p = libc::sched_param { sched_priority: 1 };
            libc::sched_setscheduler(0, libc::SCHED_FIFO, &p);
        }
        // SAFETY: pidfd_open(2) takes a pid and flags and returns a new fd or -1.
        let fd = unsafe { libc::syscall(libc::SYS_pidfd_open, pid as libc::pid_t, 0) } as i32;
        let _ = ready_tx.send(());
        if fd < 0 {
            return None;
        }
        let mut pfd = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd; -1 waits until the process has exited.
        let rc = unsafe { libc::poll(&mut pfd, 1, -1) };
        let t = crate::monotonic_ns();
        // SAFETY: closing the pidfd this thread opened.
        unsafe { libc::close(fd) };
        (rc > 0).then_some(t)
    });
    ready_rx
        .recv()
        .expect("the exit witness thread ended before it was ready");
    let killed_ns = crate::monotonic_ns();
    crate::kill(pid, libc::SIGKILL);
    KilledPeer { killed_ns, exit }
}

impl KilledPeer {
    /// CLOCK_MONOTONIC (ns) when the kernel reported the process exited (its pidfd became
    /// readable). Panics if the witness could not watch it (pidfd_open failed: no such
    /// process, or a kernel before 5.3).
    pub fn exited_ns(self) -> u64 {
        self.exit
            .join()
            .expect("the exit witness thread panicked")
            .expect("pidfd_open failed on the killed process")
    }
}
