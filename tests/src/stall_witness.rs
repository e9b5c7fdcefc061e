//! A witness of host stalls for tests that bound a reaction time: one thread pinned to each
//! CPU sleeps 1 ms at a time and records how late each sleep ended. A test that allows a host
//! stall on top of its bound asks the witness, an instrument independent of the daemons under
//! test, whether the host stopped a CPU in the window; a slow reaction without such a stall
//! still fails.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// One late wake-up: when the sleep should have ended and how late it ended (ns,
/// CLOCK_MONOTONIC).
#[derive(Debug, Clone, Copy)]
struct Late {
    due_ns: u64,
    late_ns: u64,
}

/// Wake-ups later than this are kept (a SCHED_OTHER thread beside a FIFO loop is late by
/// tens of µs; a host stall by milliseconds).
const KEEP_LATE_NS: u64 = 500_000;

/// Threads watching every CPU for stalls until dropped.
pub struct StallWitness {
    stop: Arc<AtomicBool>,
    seen: Arc<Mutex<Vec<Late>>>,
    threads: Vec<JoinHandle<()>>,
}

impl StallWitness {
    /// Starts one witness thread per online CPU, each pinned to its CPU.
    pub fn start() -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let seen = Arc::new(Mutex::new(Vec::new()));
        // SAFETY: sysconf has no preconditions.
        let cpus = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) }.max(1) as usize;
        let threads = (0..cpus)
            .map(|cpu| {
                let (stop, seen) = (Arc::clone(&stop), Arc::clone(&seen));
                std::thread::spawn(move || watch(cpu, &stop, &seen))
            })
            .collect();
        Self {
            stop,
            seen,
            threads,
        }
    }

    /// The longest stall (ns) of any CPU that overlapped `[from_ns, to_ns]`: a sleep due in
    /// the window, or one due before it that ended inside or after it.
    pub fn longest_in(&self, from_ns: u64, to_ns: u64) -> u64 {
        self.seen
            .lock()
            .expect("a witness thread panicked")
            .iter()
            .filter(|l| l.due_ns <= to_ns && l.due_ns + l.late_ns >= from_ns)
            .map(|l| l.late_ns)
            .max()
            .unwrap_or(0)
    }
}

impl Drop for StallWitness {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

fn watch(cpu: usize, stop: &AtomicBool, seen: &Mutex<Vec<Late>>) {
    // SAFETY: a zeroed cpu_set_t with one CPU set, applied to the calling thread (tid 0).
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
    }
    while !stop.load(Ordering::Relaxed) {
        let due = crate::monotonic_ns() + 1_000_000;
        std::thread::sleep(Duration::from_millis(1));
        let late = crate::monotonic_ns().saturating_sub(due);
        if late >= KEEP_LATE_NS {
            if let Ok(mut v) = seen.lock() {
                v.push(Late {
                    due_ns: due,
                    late_ns: late,
                });
            }
        }
    }
}
