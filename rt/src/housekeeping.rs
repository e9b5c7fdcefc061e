//! Where a daemon's non-real-time threads run (its "housekeeping" CPUs): the telemetry and log
//! writers, the control service, the peer watch and the systemd notifier. They are SCHED_OTHER,
//! so the loop preempts them, but on the loop's CPU they still cost it: a writer formatting
//! 10 000 telemetry rows a second evicts the loop's code and data from that core's caches and
//! enters kernel sections (page cache, file system) that delay the loop's wake-up until they
//! end. Keeping them on other CPUs measured as the difference between meeting and missing the
//! bench's wake-up target at 10 kHz (README "Timing"). The set is chosen by the scenario
//! (`housekeeping_cpus` in `[rt.controller]` / `[rt.plant]`, with a default that avoids the
//! loops' CPUs); this module only applies it.

use std::sync::atomic::{AtomicU64, Ordering};

/// CPUs representable in the process-wide set (bits of [`SET`]); a higher CPU is refused.
pub const MAX_HOUSEKEEPING_CPU: usize = 255;

/// The housekeeping set as a bit mask, all zero until [`place_other_threads`] stores one.
/// Written once by the set-up before the loop starts and read by helper threads as they start:
/// atomics, so that the loop thread never shares a lock with them.
static SET: [AtomicU64; 4] = [
    AtomicU64::new(0),
    AtomicU64::new(0),
    AtomicU64::new(0),
    AtomicU64::new(0),
];

/// The CPUs the calling thread may run on now (before a loop thread pins itself: the
/// process's own set, as `taskset` or a cgroup cpuset left it). Empty if the kernel refuses.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: a zeroed cpu_set_t filled in by sched_getaffinity for the calling thread; CPU_ISSET
    // is read below CPU_SETSIZE only.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

fn cpu_set_of(cpus: &[usize]) -> libc::cpu_set_t {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET is called below its size only.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in cpus.iter().filter(|&&c| c < libc::CPU_SETSIZE as usize) {
            libc::CPU_SET(c, &mut set);
        }
        set
    }
}

fn set_affinity(tid: libc::pid_t, cpus: &[usize]) -> std::io::Result<()> {
    let set = cpu_set_of(cpus);
    // SAFETY: sched_setaffinity with a valid, initialised cpu_set_t of the size given.
    let rc = unsafe { libc::sched_setaffinity(tid, std::mem::size_of::<libc::cpu_set_t>(), &set) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

fn mask_of(cpus: &[usize]) -> [u64; 4] {
    let mut words = [0u64; 4];
    for &c in cpus.iter().filter(|&&c| c <= MAX_HOUSEKEEPING_CPU) {
        words[c / 64] |= 1 << (c % 64);
    }
    words
}

fn cpus_of_mask(words: [u64; 4]) -> Vec<usize> {
    (0..=MAX_HOUSEKEEPING_CPU)
        .filter(|&c| words[c / 64] & (1 << (c % 64)) != 0)
        .collect()
}

fn store(cpus: &[usize]) {
    for (slot, w) in SET.iter().zip(mask_of(cpus)) {
        slot.store(w, Ordering::Release);
    }
}

/// The stored housekeeping set, empty if none was stored.
pub fn housekeeping_cpus() -> Vec<usize> {
    cpus_of_mask(std::array::from_fn(|i| SET[i].load(Ordering::Acquire)))
}

/// Stores `cpus` as the process's housekeeping set and moves every thread of the process but
/// the calling one (the loop) onto it. Threads started later by a helper inherit it; a helper
/// started from the loop thread calls [`enter_housekeeping_cpus`] itself. On a refusal, says
/// what the kernel refused.
pub(crate) fn place_other_threads(cpus: &[usize]) -> Result<(), String> {
    if let Some(c) = cpus.iter().find(|&&c| c > MAX_HOUSEKEEPING_CPU) {
        return Err(format!(
            "CPU {c} is above the highest supported ({MAX_HOUSEKEEPING_CPU})"
        ));
    }
    if cpus.is_empty() {
        return Err("the set is empty".to_string());
    }
    // Stored before the sweep: a helper that starts meanwhile reads it and places itself.
    store(cpus);
    // SAFETY: gettid has no preconditions.
    let me = unsafe { libc::gettid() };
    let tasks = std::fs::read_dir("/proc/self/task")
        .map_err(|e| format!("cannot list /proc/self/task: {e}"))?;
    for tid in tasks
        .flatten()
        .filter_map(|t| t.file_name().to_str()?.parse::<libc::pid_t>().ok())
        .filter(|&tid| tid != me)
    {
        match set_affinity(tid, cpus) {
            Ok(()) => {}
            // The thread ended between the listing and now.
            Err(e) if e.raw_os_error() == Some(libc::ESRCH) => {}
            Err(e) => return Err(format!("thread {tid}: {e}")),
        }
    }
    Ok(())
}

/// Places the calling helper thread on the housekeeping set, or on every CPU the process may
/// use when none was stored (a helper spawned from the pinned loop thread would otherwise
/// inherit the loop's CPU). Best effort: a refusal leaves the inherited affinity.
pub fn enter_housekeeping_cpus() {
    let mut cpus = housekeeping_cpus();
    if cpus.is_empty() {
        // SAFETY: sysconf has no preconditions.
        let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_CONF) }.max(1) as usize;
        cpus = (0..n).collect();
    }
    // The kernel intersects this with the process's cpuset (cgroup) if it has one.
    let _ = set_affinity(0, &cpus);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_set_round_trips_through_the_bit_mask() {
        // The pure encoding only: the process-wide set is read by other tests' helper threads.
        assert_eq!(cpus_of_mask(mask_of(&[0, 3, 64, 200])), vec![0, 3, 64, 200]);
        assert!(cpus_of_mask(mask_of(&[])).is_empty());
        assert!(cpus_of_mask(mask_of(&[256])).is_empty());
    }

    #[test]
    fn the_allowed_set_is_not_empty() {
        assert!(!allowed_cpus().is_empty());
    }
}
