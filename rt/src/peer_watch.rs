//! Watching a peer process for death from a non-real-time thread: the loop only reads atomics.
//! A plant or controller killed with SIGKILL is seen once the watcher thread wakes from its
//! pidfd poll and the loop reads the flag on its next tick: a few ms end to end (the measured
//! detection time is in the README), not after a stale-frame timeout.
//!
//! A death is never lost to a change of peer: naming a new pid in the same tick as the old
//! one died still reports the old one's death once (the drive must brake for it, and the new
//! peer must re-arm). The watcher thread makes itself non-real-time as it starts (SCHED_OTHER,
//! the housekeeping CPUs), whatever thread spawned it: it must never compete with the loop it
//! serves.

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::time::Duration;

#[derive(Debug, Default)]
struct Shared {
    /// The pid watched now (0 = none yet).
    pid: AtomicU32,
    /// The last pid seen dead (0 = none): the current peer is dead iff it equals `pid`.
    dead_pid: AtomicU32,
    /// A death the loop has not been told of yet (of the current peer or of one before it).
    unread_death: AtomicBool,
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
            .spawn(move || {
                make_this_thread_non_real_time();
                watch_loop(&s);
            })
            .map_err(crate::RtError::Thread)?;
        Ok(Self { shared })
    }

    /// Watches `pid` from now on (lock-free, allocation-free). A new pid replaces the old one
    /// (a new peer process took over); a death of the old one not yet read through
    /// [`PeerWatch::is_dead`] is still reported there once.
    pub fn watch(&self, pid: u32) {
        if pid != 0 {
            self.shared.pid.store(pid, Ordering::Release);
        }
    }

    /// The pid being watched (0 = none yet).
    pub fn pid(&self) -> u32 {
        self.shared.pid.load(Ordering::Acquire)
    }

    /// True once the watched process has exited; also true once (on this call) for the
    /// death of a process watched before it that this call has not reported yet.
    pub fn is_dead(&self) -> bool {
        let unread = self.shared.unread_death.swap(false, Ordering::AcqRel);
        let pid = self.shared.pid.load(Ordering::Acquire);
        unread || (pid != 0 && self.shared.dead_pid.load(Ordering::Acquire) == pid)
    }
}

impl Drop for PeerWatch {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
    }
}

/// SCHED_OTHER on the housekeeping CPUs (every CPU if the process has not set them): a thread
/// inherits its spawner's policy and affinity, and the daemons may spawn this one from their
/// SCHED_FIFO loop thread pinned to the loop's CPU.
/// At nice -20 where allowed (root): still no real-time class, so it can never delay the
/// loop, but the fair scheduler wakes it promptly when the pidfd fires on a loaded host
/// (at nice 0 the death reached the loop 6.2-6.5 ms after a SIGKILL in 2 runs of
/// `controller_killed_plant_brakes_within_timeout...` on this 2-CPU machine under a parallel
/// build, against the 5 ms the test allows; at nice -20, 3 of 5 runs were within it, the
/// others 5.5 and 10.7 ms: the price of a watcher that can never delay the loop). Best effort:
/// a failure leaves nice 0, or the inherited setting (the watcher mostly sleeps in poll, so
/// even then it takes the loop's CPU only for microseconds).
fn make_this_thread_non_real_time() {
    // SAFETY: plain sched_* calls on the calling thread (tid 0) with valid arguments.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        let _ = libc::sched_setscheduler(0, libc::SCHED_OTHER, &param);
        // PRIO_PROCESS with 0 is the calling thread on Linux (nice is per thread).
        let _ = libc::setpriority(libc::PRIO_PROCESS, 0, -20);
    }
    crate::enter_housekeeping_cpus();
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

fn open_pidfd(pid: u32) -> i32 {
    // SAFETY: pidfd_open(2) takes a pid and flags and returns a new fd or -1.
    unsafe { libc::syscall(libc::SYS_pidfd_open, pid as libc::pid_t, 0) as i32 }
}

fn close_fd(fd: i32) {
    if fd >= 0 {
        // SAFETY: closing a pidfd this thread opened.
        unsafe {
            libc::close(fd);
        }
    }
}

/// True if the process behind pidfd `fd` (or, without one, `pid`) has exited, waiting at
/// most `timeout_ms` for it.
fn exited(fd: i32, pid: u32, timeout_ms: i32) -> bool {
    if fd >= 0 {
        let mut pfd = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd.
        let rc = unsafe { libc::poll(&mut pfd, 1, timeout_ms) };
        rc > 0
    } else {
        if timeout_ms > 0 {
            std::thread::sleep(Duration::from_millis(1));
        }
        !alive(pid) || zombie_or_gone(pid)
    }
}

fn report_death(s: &Shared, pid: u32) {
    s.dead_pid.store(pid, Ordering::Release);
    s.unread_death.store(true, Ordering::Release);
}

fn watch_loop(s: &Shared) {
    let mut watched = 0u32;
    let mut fd = -1;
    let mut reported = false;
    while !s.stop.load(Ordering::Acquire) {
        let pid = s.pid.load(Ordering::Acquire);
        if pid == 0 {
            std::thread::sleep(Duration::from_millis(5));
            continue;
        }
        if pid != watched {
            // The loop named a new peer: the old one may have died just before (the new
            // one's first command arrived in the same tick). Its death must still be heard.
            if watched != 0 && !reported && exited(fd, watched, 0) {
                report_death(s, watched);
            }
            close_fd(fd);
            fd = open_pidfd(pid);
            watched = pid;
            reported = false;
        }
        if reported {
            std::thread::sleep(Duration::from_millis(5));
            continue;
        }
        // A short timeout, so that a new pid or `stop` is noticed.
        if exited(fd, watched, 20) {
            report_death(s, watched);
            reported = true;
        }
    }
    close_fd(fd);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sees_a_child_die() {
        let mut child = std::process::Command::new("sleep")
            .arg("0.2")
            .spawn()
            .unwrap();
        let w = PeerWatch::start("test").unwrap();
        w.watch(child.id());
        assert!(!w.is_dead());
        let t = std::time::Instant::now();
        while !w.is_dead() && t.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(w.is_dead(), "the watcher did not see the child exit");
        child.wait().unwrap();
        // A new peer takes over: alive again until it dies too.
        let mut second = std::process::Command::new("sleep")
            .arg("0.2")
            .spawn()
            .unwrap();
        w.watch(second.id());
        assert!(!w.is_dead());
        let t = std::time::Instant::now();
        while !w.is_dead() && t.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(w.is_dead(), "the watcher did not follow the new peer");
        second.wait().unwrap();
    }

    /// Polls `is_dead` for up to `for_ms`; true if it said so once.
    fn reports_death_within(w: &PeerWatch, for_ms: u64) -> bool {
        let t = std::time::Instant::now();
        while t.elapsed() < Duration::from_millis(for_ms) {
            if w.is_dead() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        false
    }

    #[test]
    fn f06_a_death_is_reported_even_if_a_new_peer_is_named_in_the_same_tick() {
        let w = PeerWatch::start("test").unwrap();
        for seen_before_switch in [true, false] {
            let mut first = std::process::Command::new("sleep")
                .arg("10")
                .spawn()
                .unwrap();
            let mut second = std::process::Command::new("sleep")
                .arg("10")
                .spawn()
                .unwrap();
            w.watch(first.id());
            // Let the watcher open its pidfd on the first peer.
            std::thread::sleep(Duration::from_millis(50));
            assert!(!w.is_dead());
            first.kill().unwrap();
            first.wait().unwrap();
            if seen_before_switch {
                // The watcher saw the death, the loop has not asked yet.
                std::thread::sleep(Duration::from_millis(50));
            }
            // The loop takes the new peer's command before it asks about deaths.
            w.watch(second.id());
            assert!(
                reports_death_within(&w, 500),
                "the first peer's death was never reported (seen by the watcher before the switch: {seen_before_switch})"
            );
            // Reported once: the new peer is alive.
            std::thread::sleep(Duration::from_millis(50));
            assert!(!w.is_dead(), "the new peer was taken for dead");
            second.kill().unwrap();
            second.wait().unwrap();
            assert!(
                reports_death_within(&w, 2000),
                "the new peer's death was missed"
            );
        }
    }

    /// The kernel's thread id of this process's thread named `comm`, if any.
    fn tid_named(comm: &str) -> Option<i32> {
        std::fs::read_dir("/proc/self/task")
            .ok()?
            .flatten()
            .find(|t| {
                std::fs::read_to_string(t.path().join("comm"))
                    .map(|c| c.trim() == comm)
                    .unwrap_or(false)
            })
            .and_then(|t| t.file_name().to_str()?.parse().ok())
    }

    /// CPUs a thread may run on.
    fn cpus_of(tid: i32) -> usize {
        // SAFETY: a zeroed cpu_set_t filled in by sched_getaffinity for an existing tid.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            assert_eq!(
                libc::sched_getaffinity(tid, std::mem::size_of::<libc::cpu_set_t>(), &mut set),
                0
            );
            libc::CPU_COUNT(&set) as usize
        }
    }

    #[test]
    fn f13_the_watcher_thread_is_not_real_time_whoever_spawned_it() {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            eprintln!("f13 skipped: setting SCHED_FIFO on the spawning thread needs root");
            return;
        }
        let all_cpus = cpus_of(0);
        // The spawning thread is what the daemons' loop thread is: SCHED_FIFO, pinned to CPU 0.
        let handle = std::thread::spawn(|| {
            // SAFETY: plain sched_* calls on the calling thread (tid 0) with valid arguments.
            unsafe {
                let p = libc::sched_param { sched_priority: 10 };
                assert_eq!(libc::sched_setscheduler(0, libc::SCHED_FIFO, &p), 0);
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(0, &mut set);
                assert_eq!(
                    libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set),
                    0
                );
            }
            PeerWatch::start("f13").unwrap()
        });
        let w = handle.join().unwrap();
        let t = std::time::Instant::now();
        let tid = loop {
            if let Some(tid) = tid_named("f13-peer-watch") {
                break tid;
            }
            assert!(t.elapsed() < Duration::from_secs(2), "no watcher thread");
            std::thread::sleep(Duration::from_millis(5));
        };
        // The watcher sets itself up as it starts: give it a moment.
        std::thread::sleep(Duration::from_millis(50));
        // SAFETY: sched_getscheduler on an existing tid.
        let policy = unsafe { libc::sched_getscheduler(tid) };
        assert_eq!(
            policy,
            libc::SCHED_OTHER,
            "the peer-watch thread runs under policy {policy} (SCHED_FIFO = {})",
            libc::SCHED_FIFO
        );
        assert_eq!(
            cpus_of(tid),
            all_cpus,
            "the peer-watch thread is confined to fewer CPUs than the process may use"
        );
        drop(w);
    }
}
