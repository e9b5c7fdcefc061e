//! `armloop doctor`: checks what real-time operation needs on this host (SCHED_FIFO,
//! RLIMIT_RTPRIO, RLIMIT_MEMLOCK, the kernel's preemption model, isolated CPUs,
//! /dev/cpu_dma_latency, sched_rt_runtime_us, /dev/shm space, stale iceoryx2 nodes) and says
//! what to change. Exit status 0 only when every check is OK. With `--port PORT` it checks
//! the servo bus's serial port instead (`serial_port.rs`).
//!
//! The parsers and judgments work on text (`judge.rs`, tested on fixed strings); [`run_checks`]
//! here reads the host.

mod judge;
mod serial_port;

pub use judge::*;
pub use serial_port::{port_checks, render_port};

/// How a check came out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
pub enum Level {
    Ok,
    Warn,
    Fail,
}

impl Level {
    fn tag(self) -> &'static str {
        match self {
            Self::Ok => "OK  ",
            Self::Warn => "WARN",
            Self::Fail => "FAIL",
        }
    }
}

/// One check: what was found, and what to change when it is not OK.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Check {
    pub name: &'static str,
    pub level: Level,
    pub found: String,
    /// The exact command or setting to change ("" when OK).
    pub fix: String,
}

pub(crate) fn check(
    name: &'static str,
    level: Level,
    found: impl Into<String>,
    fix: impl Into<String>,
) -> Check {
    Check {
        name,
        level,
        found: found.into(),
        fix: fix.into(),
    }
}

/// Tries SCHED_FIFO at `priority` on a throw-away thread.
fn try_fifo(priority: u8) -> Result<(), String> {
    let handle = std::thread::spawn(move || {
        let param = libc::sched_param {
            sched_priority: i32::from(priority),
        };
        // SAFETY: sets the policy of this (throw-away) thread with a valid parameter struct.
        let rc =
            unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
        if rc == 0 {
            Ok(())
        } else {
            Err(std::io::Error::from_raw_os_error(rc).to_string())
        }
    });
    handle
        .join()
        .unwrap_or_else(|_| Err("the test thread panicked".to_string()))
}

fn shm_free_bytes() -> Option<u64> {
    let path = std::ffi::CString::new("/dev/shm").ok()?;
    // SAFETY: statvfs fills the struct we own; the path is a valid C string.
    let mut st: libc::statvfs = unsafe { core::mem::zeroed() };
    let rc = unsafe { libc::statvfs(path.as_ptr(), &mut st) };
    (rc == 0).then(|| st.f_bavail as u64 * st.f_frsize as u64)
}

fn read(path: &str) -> String {
    std::fs::read_to_string(path).unwrap_or_default()
}

/// Runs every check on this host for a controller at `priority` pinned with the plant to
/// `cpus`, waking by sleep or (`spin`) by sleep-then-spin.
pub fn run_checks(priority: u8, cpus: &[usize], spin: Option<SpinUse>) -> Vec<Check> {
    // SAFETY: geteuid has no preconditions.
    let root = unsafe { libc::geteuid() } == 0;
    let limits = read("/proc/self/limits");
    let mut out = Vec::new();
    out.push(match try_fifo(priority) {
        Ok(()) => check("SCHED_FIFO", Level::Ok, format!("permitted (priority {priority} set on a test thread)"), ""),
        Err(e) => check(
            "SCHED_FIFO",
            Level::Fail,
            format!("refused at priority {priority}: {e}"),
            format!("run as root, or `setcap cap_sys_nice+ep $(which controller plant-emulator)`, or raise RLIMIT_RTPRIO to {priority}"),
        ),
    });
    out.push(judge_rtprio(
        parse_limit(&limits, "Max realtime priority"),
        root,
        priority,
    ));
    out.push(judge_memlock(
        parse_limit(&limits, "Max locked memory"),
        root,
    ));
    out.push(judge_preempt(&armloop_rt::kernel_preempt_model()));
    let cmdline = read("/proc/cmdline");
    let isolated = parse_cpu_list(&read("/sys/devices/system/cpu/isolated"))
        .filter(|v| !v.is_empty())
        .or_else(|| cmdline_value(&cmdline, "isolcpus").and_then(parse_cpu_list))
        .unwrap_or_default();
    let nohz = parse_cpu_list(&read("/sys/devices/system/cpu/nohz_full")).unwrap_or_default();
    // Isolate the loops' CPUs, but always leave one CPU for everything else (on a 2-CPU host:
    // the controller's only).
    let online_cpus = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let mut to_isolate: Vec<usize> = cpus.to_vec();
    to_isolate.dedup();
    if to_isolate.len() >= online_cpus {
        to_isolate.truncate(online_cpus.saturating_sub(1).max(1));
    }
    out.push(judge_isolated(&isolated, &nohz, &to_isolate));
    out.push(
        match std::fs::OpenOptions::new().write(true).open("/dev/cpu_dma_latency") {
            Ok(_) => check("/dev/cpu_dma_latency", Level::Ok, "writable: the daemons hold it at 0 µs while running (idle CPUs keep polling)", ""),
            Err(e) => check(
                "/dev/cpu_dma_latency",
                Level::Warn,
                format!("cannot open for writing ({e}): idle CPUs sleep deeply and wake-ups take ~4x longer on a VM"),
                "run as root, or a udev rule `KERNEL==\"cpu_dma_latency\", GROUP=\"realtime\", MODE=\"0660\"` and add the user to that group",
            ),
        },
    );
    out.push(judge_rt_runtime(
        &read("/proc/sys/kernel/sched_rt_runtime_us"),
        spin,
    ));
    out.push(judge_shm(shm_free_bytes()));
    let online = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let missing: Vec<String> = cpus
        .iter()
        .filter(|c| **c >= online)
        .map(usize::to_string)
        .collect();
    out.push(if missing.is_empty() {
        check(
            "CPUs",
            Level::Ok,
            format!("{online} online; controller and plant pinned to {cpus:?}"),
            "",
        )
    } else {
        check(
            "CPUs",
            Level::Fail,
            format!(
                "{online} online; CPU(s) {} named by the scenario's [rt] do not exist",
                missing.join(",")
            ),
            "set `cpu` in [rt.controller] and [rt.plant] to existing CPUs",
        )
    });
    out.push(judge_nodes(&ipc_types::list_nodes()));
    out
}

/// The printed table and the verdict.
pub fn render(checks: &[Check]) -> String {
    let mut out = String::from("armloop doctor: what real-time operation needs on this host\n");
    for c in checks {
        out += &format!("  {}  {:<22} {}\n", c.level.tag(), c.name, c.found);
        if !c.fix.is_empty() {
            out += &format!("        {:<22} → {}\n", "", c.fix);
        }
    }
    let count = |l: Level| checks.iter().filter(|c| c.level == l).count();
    out += &format!(
        "verdict: {} OK, {} WARN, {} FAIL: {}\n",
        count(Level::Ok),
        count(Level::Warn),
        count(Level::Fail),
        match worst(checks) {
            Level::Ok => "fit for real-time operation",
            Level::Warn => "runs, but latency tails will be long (see WARN lines)",
            Level::Fail => "real-time operation will be refused or degraded (see FAIL lines)",
        }
    );
    out
}

/// The worst level of all checks.
pub fn worst(checks: &[Check]) -> Level {
    checks.iter().map(|c| c.level).max().unwrap_or(Level::Ok)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_verdict_is_the_worst_check() {
        let ok = check("a", Level::Ok, "", "");
        let warn = check("b", Level::Warn, "", "x");
        assert_eq!(worst(std::slice::from_ref(&ok)), Level::Ok);
        assert_eq!(worst(&[ok.clone(), warn.clone()]), Level::Warn);
        assert!(render(&[ok, warn]).contains("1 OK, 1 WARN, 0 FAIL"));
    }
}
