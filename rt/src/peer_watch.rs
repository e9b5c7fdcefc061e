//! Watching a peer process for death from a non-real-time thread: the loop only reads an
//! atomic flag. A plant or controller killed with SIGKILL is seen within microseconds
//! (pidfd), not after a stale-frame timeout.

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::time::Duration;

#[derive(Debug, Default)]
struct Shared {
    pid: AtomicU32,
    dead: AtomicBool,
    stop: AtomicBool,
}

/// The loop's handle: tell it whom to watch, ask whether it died.
#[derive(Debug)]
pub struct PeerWatch {
    shared: Arc<Shared>,
}

impl PeerWatch {
    /// Starts the watcher thread (idle until [`PeerWatch::watch`] names a pid).
    pub fn start(name: &str) -> Result<Self, crate::RtError> {
        let shared = Arc::new(Shared::default());
        let s = Arc::clone(&shared);
        std::thread::Builder::new()
            .name(format!("{name}-peer-watch"))
            .spawn(move || watch_loop(&s))
            .map_err(crate::RtError::Thread)?;
        Ok(Self { shared })
    }

    /// Watches `pid` from now on (the first non-zero pid wins; lock-free, allocation-free).
    pub fn watch(&self, pid: u32) {
        if pid != 0 {
            let _ = self
                .shared
                .pid
                .compare_exchange(0, pid, Ordering::AcqRel, Ordering::Relaxed);
        }
    }

    /// The pid being watched (0 = none yet).
    pub fn pid(&self) -> u32 {
        self.shared.pid.load(Ordering::Acquire)
    }

    /// True once the watched process has exited.
    pub fn is_dead(&self) -> bool {
        self.shared.dead.load(Ordering::Acquire)
    }
}

impl Drop for PeerWatch {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
    }
}

fn alive(pid: u32) -> bool {
    // SAFETY: kill with signal 0 only checks existence.
    let rc = unsafe { libc::kill(pid as libc::pid_t, 0) };
    rc == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

fn zombie_or_gone(pid: u32) -> bool {
    // A zombie (dead, not yet reaped by its parent) still answers kill(pid, 0).
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => stat
            .rfind(')')
            .and_then(|i| stat[i + 1..].split_whitespace().next())
            .map(|state| state == "Z" || state == "X")
            .unwrap_or(false),
        Err(_) => true,
    }
}

fn watch_loop(s: &Shared) {
    let pid = loop {
        if s.stop.load(Ordering::Acquire) {
            return;
        }
        let pid = s.pid.load(Ordering::Acquire);
        if pid != 0 {
            break pid;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    // SAFETY: pidfd_open(2) takes a pid and flags and returns a new fd or -1.
    let fd = unsafe { libc::syscall(libc::SYS_pidfd_open, pid as libc::pid_t, 0) } as i32;
    loop {
        if s.stop.load(Ordering::Acquire) {
            break;
        }
        let died = if fd >= 0 {
            let mut pfd = libc::pollfd {
                fd,
                events: libc::POLLIN,
                revents: 0,
            };
            // SAFETY: one valid pollfd; 100 ms timeout so that the thread can notice `stop`.
            let rc = unsafe { libc::poll(&mut pfd, 1, 100) };
            rc > 0
        } else {
            std::thread::sleep(Duration::from_millis(1));
            !alive(pid) || zombie_or_gone(pid)
        };
        if died {
            s.dead.store(true, Ordering::Release);
            break;
        }
    }
    if fd >= 0 {
        // SAFETY: closing the pidfd we opened.
        unsafe {
            libc::close(fd);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sees_a_child_die() {
        let mut child = std::process::Command::new("sleep").arg("0.2").spawn().unwrap();
        let w = PeerWatch::start("test").unwrap();
        w.watch(child.id());
        assert!(!w.is_dead());
        let t = std::time::Instant::now();
        while !w.is_dead() && t.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(w.is_dead(), "the watcher did not see the child exit");
        child.wait().unwrap();
    }
}
