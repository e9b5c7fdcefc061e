//! Real-time process set-up: SCHED_FIFO, mlockall, CPU pinning, /dev/cpu_dma_latency.
//! A refused step is reported once and the process carries on degraded, saying so.

use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::Write;

/// What the process asks for (from the scenario's `[rt]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RtRequest {
    /// SCHED_FIFO priority 1..=99, or `None` to stay SCHED_OTHER.
    pub fifo_priority: Option<u8>,
    /// CPU to pin the calling thread to.
    pub cpu: Option<usize>,
    /// mlockall(MCL_CURRENT | MCL_FUTURE).
    pub lock_memory: bool,
    /// Hold /dev/cpu_dma_latency open at 0 µs while running (as cyclictest does).
    pub hold_cpu_dma_latency: bool,
    /// CPUs for the process's other (non-real-time) threads (see `housekeeping`). Absent in a
    /// scenario: resolved by the scenario layer before the set-up (the CPUs no loop is pinned
    /// to); absent here: the other threads stay where they are.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub housekeeping_cpus: Option<Vec<usize>>,
}

/// What the process actually obtained. Goes into every report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RtReport {
    /// "SCHED_FIFO" or "SCHED_OTHER".
    pub policy: String,
    /// The priority obtained (0 for SCHED_OTHER).
    pub priority: i32,
    /// The CPU the thread is pinned to, if pinning worked.
    pub cpu: Option<usize>,
    /// Whether mlockall succeeded.
    pub memory_locked: bool,
    /// Whether /dev/cpu_dma_latency is held at 0.
    pub cpu_dma_latency_held: bool,
    /// The CPUs the process's other threads were moved to (empty: left where they were).
    #[serde(default)]
    pub housekeeping_cpus: Vec<usize>,
    /// The kernel's preemption model (see [`crate::kernel_preempt_model`]).
    pub kernel_preempt: String,
    /// One line per refused step: what was refused and why; empty when fully real-time.
    pub degraded: Vec<String>,
}

/// Keeps what must stay held while the loop runs (the cpu_dma_latency file descriptor).
#[derive(Debug)]
pub struct RtGuard {
    _dma_latency: Option<File>,
}

fn set_fifo(priority: u8) -> Result<(), String> {
    use thread_priority::unix::{
        set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy,
        ScheduleParams, ThreadSchedulePolicy,
    };
    use thread_priority::ThreadPriority;
    let prio = ThreadPriority::from_posix(ScheduleParams {
        sched_priority: i32::from(priority),
    });
    set_thread_priority_and_policy(
        thread_native_id(),
        prio,
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map_err(|e| format!("{e:?}"))
}

fn lock_memory() -> Result<(), String> {
    // SAFETY: plain syscall without pointers.
    let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

fn hold_dma_latency() -> Result<File, String> {
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/cpu_dma_latency")
        .map_err(|e| e.to_string())?;
    f.write_all(&0i32.to_ne_bytes())
        .map_err(|e| e.to_string())?;
    Ok(f)
}

/// Applies `req` to the calling thread (and process, for mlockall). Never fails: every refused
/// step is printed once to stderr, prefixed by `who`, and listed in [`RtReport::degraded`].
pub fn apply_rt_setup(who: &str, req: &RtRequest) -> (RtGuard, RtReport) {
    let mut degraded = Vec::new();
    let mut note = |what: String| {
        eprintln!("{who}: real-time set-up degraded: {what}");
        degraded.push(what);
    };

    let (policy, priority) = match req.fifo_priority {
        Some(p) => match set_fifo(p) {
            Ok(()) => ("SCHED_FIFO".to_string(), i32::from(p)),
            Err(e) => {
                note(format!(
                    "SCHED_FIFO priority {p} refused ({e}); running SCHED_OTHER. Run as root or raise RLIMIT_RTPRIO"
                ));
                ("SCHED_OTHER".to_string(), 0)
            }
        },
        None => ("SCHED_OTHER".to_string(), 0),
    };

    let cpu = match req.cpu {
        Some(id) => {
            let known = core_affinity::get_core_ids()
                .map(|ids| ids.iter().any(|c| c.id == id))
                .unwrap_or(false);
            if known && core_affinity::set_for_current(core_affinity::CoreId { id }) {
                Some(id)
            } else {
                note(format!(
                    "pinning to CPU {id} refused (no such CPU or not permitted); not pinned"
                ));
                None
            }
        }
        None => None,
    };

    // After the pinning: the calling thread is the loop, every other one is housekeeping.
    let housekeeping_cpus = match &req.housekeeping_cpus {
        Some(cpus) => match crate::housekeeping::place_other_threads(cpus) {
            Ok(()) => cpus.clone(),
            Err(e) => {
                note(format!(
                    "moving the non-real-time threads to CPUs {cpus:?} refused ({e}); they may run on the loop's CPU"
                ));
                Vec::new()
            }
        },
        None => Vec::new(),
    };

    let memory_locked = req.lock_memory
        && match lock_memory() {
            Ok(()) => true,
            Err(e) => {
                note(format!(
                    "mlockall refused ({e}); pages may fault. Run as root or raise RLIMIT_MEMLOCK"
                ));
                false
            }
        };

    let dma = if req.hold_cpu_dma_latency {
        match hold_dma_latency() {
            Ok(f) => Some(f),
            Err(e) => {
                note(format!(
                    "/dev/cpu_dma_latency not held ({e}); idle CPUs may sleep deeply"
                ));
                None
            }
        }
    } else {
        None
    };

    let report = RtReport {
        policy,
        priority,
        cpu,
        memory_locked,
        cpu_dma_latency_held: dma.is_some(),
        housekeeping_cpus,
        kernel_preempt: crate::host::kernel_preempt_model(),
        degraded,
    };
    (RtGuard { _dma_latency: dma }, report)
}
