//! Facts about the host that every timing report states: kernel, preemption model, CPU.

use serde::{Deserialize, Serialize};

/// The kernel's preemption model: "PREEMPT_RT", "PREEMPT_DYNAMIC(<mode>)", "PREEMPT",
/// "voluntary/none" or "unknown", from /sys/kernel/realtime, /sys/kernel/debug/sched/preempt
/// and /proc/version.
pub fn kernel_preempt_model() -> String {
    if std::fs::read_to_string("/sys/kernel/realtime")
        .map(|s| s.trim() == "1")
        .unwrap_or(false)
    {
        return "PREEMPT_RT".to_string();
    }
    let version = std::fs::read_to_string("/proc/version").unwrap_or_default();
    if version.contains("PREEMPT_RT") {
        return "PREEMPT_RT".to_string();
    }
    if version.contains("PREEMPT_DYNAMIC") {
        // The active mode is shown in brackets, e.g. "none voluntary (full)"; debugfs may be absent.
        let mode = std::fs::read_to_string("/sys/kernel/debug/sched/preempt")
            .ok()
            .and_then(|s| {
                let start = s.find('(')?;
                let end = s[start..].find(')')?;
                Some(s[start + 1..start + end].to_string())
            })
            .or_else(|| {
                // Without debugfs, a `preempt=` boot parameter still names the mode.
                std::fs::read_to_string("/proc/cmdline").ok().and_then(|c| {
                    c.split_whitespace()
                        .find_map(|w| w.strip_prefix("preempt=").map(str::to_string))
                })
            })
            .unwrap_or_else(|| "mode unknown: no debugfs, no preempt= boot parameter".to_string());
        return format!("PREEMPT_DYNAMIC({mode})");
    }
    if version.contains("PREEMPT") {
        return "PREEMPT".to_string();
    }
    if version.is_empty() {
        "unknown".to_string()
    } else {
        "voluntary/none".to_string()
    }
}

/// What the machine was, for reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HostFacts {
    /// `uname -r`.
    pub kernel_release: String,
    /// Preemption model.
    pub kernel_preempt: String,
    /// CPU model name from /proc/cpuinfo.
    pub cpu_model: String,
    /// Online CPUs.
    pub cpus: usize,
}

impl HostFacts {
    /// Reads the facts from /proc and /sys.
    pub fn read() -> Self {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let cpu_model = cpuinfo
            .lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split(':').nth(1))
            .map(|s| s.trim().to_string())
            .unwrap_or_else(|| "unknown".to_string());
        Self {
            kernel_release: std::fs::read_to_string("/proc/sys/kernel/osrelease")
                .map(|s| s.trim().to_string())
                .unwrap_or_else(|_| "unknown".to_string()),
            kernel_preempt: kernel_preempt_model(),
            cpu_model,
            // Online CPUs of the host, not of this thread's affinity mask (which pinning narrows).
            // SAFETY: sysconf has no preconditions.
            cpus: usize::try_from(unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) })
                .unwrap_or(1)
                .max(1),
        }
    }
}
