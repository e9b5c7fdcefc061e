//! The doctor's parsers of /proc and /sys text and its judgment of each finding: pure
//! functions of text and numbers, so every verdict is tested on fixed strings.

use super::{check, Check, Level};

/// A soft/hard resource limit as /proc/<pid>/limits shows it (`None` = unlimited).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limit {
    pub soft: Option<u64>,
    pub hard: Option<u64>,
}

/// Finds the limit named `name` (e.g. "Max realtime priority") in /proc/self/limits text.
pub fn parse_limit(limits: &str, name: &str) -> Option<Limit> {
    let line = limits.lines().find(|l| l.starts_with(name))?;
    let rest = line[name.len()..].split_whitespace().collect::<Vec<_>>();
    let value = |s: &str| -> Option<Option<u64>> {
        if s == "unlimited" {
            Some(None)
        } else {
            s.parse::<u64>().ok().map(Some)
        }
    };
    Some(Limit {
        soft: value(rest.first()?)?,
        hard: value(rest.get(1)?)?,
    })
}

/// Parses a kernel CPU list ("1-3,5" → [1, 2, 3, 5]); empty text is no CPU.
pub fn parse_cpu_list(text: &str) -> Option<Vec<usize>> {
    let mut out = Vec::new();
    for part in text.trim().split(',').filter(|p| !p.is_empty()) {
        // isolcpus= may carry flags first: "domain,managed_irq,1-3".
        if part.chars().all(|c| c.is_ascii_alphabetic() || c == '_') {
            continue;
        }
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (a.parse::<usize>().ok()?, b.parse::<usize>().ok()?);
                if b < a {
                    return None;
                }
                out.extend(a..=b);
            }
            None => out.push(part.parse().ok()?),
        }
    }
    Some(out)
}

/// The value of `key=` on a kernel command line.
pub fn cmdline_value<'a>(cmdline: &'a str, key: &str) -> Option<&'a str> {
    cmdline
        .split_whitespace()
        .find_map(|w| w.strip_prefix(key).and_then(|v| v.strip_prefix('=')))
}

/// Judges the preemption model string of [`armloop_rt::kernel_preempt_model`].
pub fn judge_preempt(model: &str) -> Check {
    let name = "kernel preemption";
    if model == "PREEMPT_RT" {
        return check(name, Level::Ok, "PREEMPT_RT", "");
    }
    let fix_rt = "install a PREEMPT_RT kernel (Debian: `apt-get install linux-image-rt-amd64`, then reboot into it)";
    if model.contains("(full)") || model == "PREEMPT" {
        check(
            name,
            Level::Warn,
            format!(
                "{model}: fully preemptible but not real-time; tails of a few hundred µs remain"
            ),
            fix_rt,
        )
    } else if model.starts_with("PREEMPT_DYNAMIC") {
        check(
            name,
            Level::Warn,
            format!("{model}: generic kernel, not PREEMPT_RT; ms-long latency tails are expected"),
            format!("{fix_rt}; or at least boot with `preempt=full` (GRUB_CMDLINE_LINUX in /etc/default/grub, `update-grub`, reboot)"),
        )
    } else {
        check(
            name,
            Level::Warn,
            format!("{model}: not preemptible; ms-long latency tails are expected"),
            fix_rt,
        )
    }
}

/// A sleep-then-spin wake-up's use of its CPU: `spin_us` of every `period_us` at FIFO.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SpinUse {
    pub spin_us: u64,
    pub period_us: u64,
}

impl SpinUse {
    /// The spin's share of its CPU (fraction), the cycle's own work not included.
    pub fn share(self) -> f64 {
        self.spin_us as f64 / self.period_us.max(1) as f64
    }
}

/// Judges `/proc/sys/kernel/sched_rt_runtime_us` for a controller that sleeps (`spin` None) or
/// sleeps then spins. RT throttling lets FIFO threads run that many µs of each second: a
/// spinning loop needs its spin share plus its cycles' work inside it, with room to spare.
pub fn judge_rt_runtime(text: &str, spin: Option<SpinUse>) -> Check {
    let name = "sched_rt_runtime_us";
    let spin_note = spin.map_or_else(
        || "armloop's loops sleep to absolute times".to_string(),
        |s| {
            format!(
                "the controller spins {} µs of each {} µs period ({:.0} % of its CPU at FIFO)",
                s.spin_us,
                s.period_us,
                100.0 * s.share()
            )
        },
    );
    // ASSUMPTION: 10 % of the CPU for the cycles' own work and everything else at FIFO.
    let fits = |budget_us: i64| spin.map_or(0.0, SpinUse::share) + 0.10 <= budget_us as f64 * 1e-6;
    match text.trim().parse::<i64>() {
        Ok(-1) => check(
            name,
            Level::Warn,
            format!("-1: real-time throttling off; a runaway SCHED_FIFO thread can hang its CPU ({spin_note})"),
            "`sysctl -w kernel.sched_rt_runtime_us=950000` (armloop needs no more: a sleep_spin wake-up spins at most half a period)",
        ),
        Ok(v) if v >= 900_000 && fits(v) => check(
            name,
            Level::Ok,
            format!("{v} of 1000000 µs: a FIFO thread that spins is paused {} ms each second; {spin_note}, inside that budget", (1_000_000 - v) / 1000),
            "",
        ),
        Ok(v) if !fits(v) => check(
            name,
            Level::Warn,
            format!("{v} of 1000000 µs: {spin_note}; with the cycles' own work that leaves too little of the FIFO budget, and throttling would stop the loop for {} ms each second", (1_000_000 - v) / 1000),
            "a smaller [timing] spin_us, or `sysctl -w kernel.sched_rt_runtime_us=950000`",
        ),
        Ok(v) => check(
            name,
            Level::Warn,
            format!("{v} of 1000000 µs: real-time threads are throttled for {} ms each second ({spin_note})", (1_000_000 - v) / 1000),
            "`sysctl -w kernel.sched_rt_runtime_us=950000`",
        ),
        Err(_) => check(name, Level::Warn, format!("unreadable ({:?})", text.trim()), "check /proc/sys/kernel/sched_rt_runtime_us"),
    }
}

/// Judges the real-time priority limit for `priority` (root bypasses it).
pub fn judge_rtprio(limit: Option<Limit>, root: bool, priority: u8) -> Check {
    let name = "RLIMIT_RTPRIO";
    let fix = format!("add `<user> - rtprio {priority}` to /etc/security/limits.conf (or `LimitRTPRIO={priority}` in the systemd unit), or run as root");
    match limit {
        _ if root => check(
            name,
            Level::Ok,
            "running as root (CAP_SYS_NICE): the limit does not apply",
            "",
        ),
        Some(Limit { soft: None, .. }) => check(name, Level::Ok, "unlimited", ""),
        Some(Limit { soft: Some(v), .. }) if v >= u64::from(priority) => {
            check(name, Level::Ok, format!("{v} ≥ {priority}"), "")
        }
        Some(Limit { soft: Some(v), .. }) => check(
            name,
            Level::Fail,
            format!("{v} < priority {priority}: SCHED_FIFO will be refused"),
            fix,
        ),
        None => check(name, Level::Warn, "not found in /proc/self/limits", fix),
    }
}

/// Bytes of locked memory the daemons need at least (mlockall of a process with iceoryx2's
/// shared memory mapped).
pub const MEMLOCK_NEEDED: u64 = 256 << 20;

/// Judges the locked-memory limit (root bypasses it).
pub fn judge_memlock(limit: Option<Limit>, root: bool) -> Check {
    let name = "RLIMIT_MEMLOCK";
    let fix = "add `<user> - memlock unlimited` to /etc/security/limits.conf (or `LimitMEMLOCK=infinity` in the systemd unit), or run as root";
    match limit {
        _ if root => check(
            name,
            Level::Ok,
            "running as root (CAP_IPC_LOCK): the limit does not apply",
            "",
        ),
        Some(Limit { soft: None, .. }) => check(name, Level::Ok, "unlimited", ""),
        Some(Limit { soft: Some(v), .. }) if v >= MEMLOCK_NEEDED => {
            check(name, Level::Ok, format!("{} MiB", v >> 20), "")
        }
        Some(Limit { soft: Some(v), .. }) => check(
            name,
            Level::Fail,
            format!(
                "{} KiB: mlockall will be refused, pages may fault in the loop",
                v >> 10
            ),
            fix,
        ),
        None => check(name, Level::Warn, "not found in /proc/self/limits", fix),
    }
}

/// Judges the isolated CPUs against the CPUs the daemons are pinned to.
pub fn judge_isolated(isolated: &[usize], nohz_full: &[usize], wanted: &[usize]) -> Check {
    let name = "isolated CPUs";
    let cpus: Vec<String> = wanted.iter().map(usize::to_string).collect();
    let fix = format!(
        "boot with `isolcpus={0} nohz_full={0} rcu_nocbs={0}` (GRUB_CMDLINE_LINUX in /etc/default/grub, `update-grub`, reboot); needs a CPU left for the rest",
        cpus.join(",")
    );
    if isolated.is_empty() {
        return check(
            name,
            Level::Warn,
            "none: the loops share their CPUs with everything else",
            fix,
        );
    }
    let missing: Vec<String> = wanted
        .iter()
        .filter(|c| !isolated.contains(c))
        .map(usize::to_string)
        .collect();
    let found = format!("isolated {:?}, nohz_full {:?}", isolated, nohz_full);
    if missing.is_empty() {
        check(name, Level::Ok, found, "")
    } else {
        check(
            name,
            Level::Warn,
            format!(
                "{found}; CPU(s) {} used by armloop are not isolated",
                missing.join(",")
            ),
            fix,
        )
    }
}

/// Judges the free space of /dev/shm (bytes).
pub fn judge_shm(free: Option<u64>) -> Check {
    let name = "/dev/shm space";
    let fix =
        "`mount -o remount,size=512M /dev/shm` (containers: `--shm-size=512m` and `--ipc=host`)";
    match free {
        Some(b) if b >= 64 << 20 => check(name, Level::Ok, format!("{} MiB free", b >> 20), ""),
        Some(b) => check(
            name,
            Level::Fail,
            format!(
                "{} MiB free: iceoryx2 may fail to create its shared memory",
                b >> 20
            ),
            fix,
        ),
        None => check(name, Level::Fail, "no /dev/shm", fix),
    }
}

/// Judges the iceoryx2 nodes of armloop found on the host.
pub fn judge_nodes(nodes: &[ipc_types::PeerNode]) -> Check {
    let name = "iceoryx2 nodes";
    let dead: Vec<String> = nodes
        .iter()
        .filter(|n| !n.alive)
        .map(|n| format!("{} (pid {})", n.name, n.pid))
        .collect();
    let alive: Vec<String> = nodes
        .iter()
        .filter(|n| n.alive)
        .map(|n| format!("{} (pid {})", n.name, n.pid))
        .collect();
    let live_note = if alive.is_empty() {
        "no live armloop node".to_string()
    } else {
        format!("live: {} (those arms are in use)", alive.join(", "))
    };
    if dead.is_empty() {
        check(name, Level::Ok, format!("no stale node; {live_note}"), "")
    } else {
        check(
            name,
            Level::Warn,
            format!("stale (dead) nodes: {}; {live_note}", dead.join(", ")),
            "`armloop doctor --clean-nodes` (`armloop run` also removes them at start)",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: &str =
        "Limit                     Soft Limit           Hard Limit           Units     \n\
Max cpu time              unlimited            unlimited            seconds   \n\
Max locked memory         8388608              8388608              bytes     \n\
Max realtime priority     0                    0                    \n\
Max realtime timeout      unlimited            unlimited            us        \n";

    #[test]
    fn limits_are_parsed_from_proc_text() {
        assert_eq!(
            parse_limit(LIMITS, "Max locked memory"),
            Some(Limit {
                soft: Some(8_388_608),
                hard: Some(8_388_608)
            })
        );
        assert_eq!(
            parse_limit(LIMITS, "Max realtime priority"),
            Some(Limit {
                soft: Some(0),
                hard: Some(0)
            })
        );
        assert_eq!(
            parse_limit(LIMITS, "Max realtime timeout"),
            Some(Limit {
                soft: None,
                hard: None
            })
        );
        assert_eq!(parse_limit(LIMITS, "Max nothing"), None);
    }

    #[test]
    fn a_user_with_the_default_limits_fails_both() {
        let rt = judge_rtprio(parse_limit(LIMITS, "Max realtime priority"), false, 80);
        assert_eq!(rt.level, Level::Fail);
        assert!(rt.fix.contains("rtprio 80"), "{}", rt.fix);
        let mem = judge_memlock(parse_limit(LIMITS, "Max locked memory"), false);
        assert_eq!(mem.level, Level::Fail);
        assert!(mem.found.contains("8192 KiB"), "{}", mem.found);
        assert_eq!(
            judge_rtprio(parse_limit(LIMITS, "Max realtime priority"), true, 80).level,
            Level::Ok
        );
        assert_eq!(judge_memlock(None, true).level, Level::Ok);
    }

    #[test]
    fn cpu_lists_and_the_command_line() {
        assert_eq!(parse_cpu_list("1-3,5\n"), Some(vec![1, 2, 3, 5]));
        assert_eq!(parse_cpu_list(""), Some(vec![]));
        assert_eq!(parse_cpu_list("domain,managed_irq,2-3"), Some(vec![2, 3]));
        assert_eq!(parse_cpu_list("3-1"), None);
        assert_eq!(parse_cpu_list("x"), Some(vec![]));
        let cmd = "BOOT_IMAGE=/vmlinuz root=/dev/vda1 isolcpus=1 nohz_full=1 preempt=none";
        assert_eq!(cmdline_value(cmd, "isolcpus"), Some("1"));
        assert_eq!(cmdline_value(cmd, "preempt"), Some("none"));
        assert_eq!(cmdline_value(cmd, "rcu_nocbs"), None);
    }

    #[test]
    fn isolation_is_judged_against_the_pinned_cpus() {
        assert_eq!(judge_isolated(&[], &[], &[0, 1]).level, Level::Warn);
        assert_eq!(judge_isolated(&[1], &[1], &[1]).level, Level::Ok);
        let c = judge_isolated(&[1], &[], &[0, 1]);
        assert_eq!(c.level, Level::Warn);
        assert!(c.found.contains("CPU(s) 0"), "{}", c.found);
        assert!(c.fix.contains("isolcpus=0,1"), "{}", c.fix);
    }

    #[test]
    fn preemption_models_are_judged() {
        assert_eq!(judge_preempt("PREEMPT_RT").level, Level::Ok);
        let c = judge_preempt("PREEMPT_DYNAMIC(none)");
        assert_eq!(c.level, Level::Warn);
        assert!(
            c.fix.contains("linux-image-rt") && c.fix.contains("preempt=full"),
            "{}",
            c.fix
        );
        assert_eq!(judge_preempt("PREEMPT_DYNAMIC(full)").level, Level::Warn);
        assert_eq!(judge_preempt("voluntary/none").level, Level::Warn);
    }

    #[test]
    fn rt_runtime_values_are_judged() {
        assert_eq!(judge_rt_runtime("950000\n", None).level, Level::Ok);
        assert_eq!(judge_rt_runtime("-1", None).level, Level::Warn);
        assert_eq!(judge_rt_runtime("500000", None).level, Level::Warn);
        assert_eq!(judge_rt_runtime("garbage", None).level, Level::Warn);
    }

    #[test]
    fn a_spinning_loop_is_judged_against_the_fifo_budget() {
        let at_1khz = SpinUse {
            spin_us: 50,
            period_us: 1000,
        };
        let c = judge_rt_runtime("950000", Some(at_1khz));
        assert_eq!(c.level, Level::Ok);
        assert!(
            c.found.contains("spins 50 µs of each 1000 µs period (5 %"),
            "{}",
            c.found
        );
        // Half of every 100 µs period plus the cycles' work does not fit in 55 %.
        let at_10khz = SpinUse {
            spin_us: 50,
            period_us: 100,
        };
        let c = judge_rt_runtime("550000", Some(at_10khz));
        assert_eq!(c.level, Level::Warn);
        assert!(c.fix.contains("spin_us"), "{}", c.fix);
        assert_eq!(judge_rt_runtime("950000", Some(at_10khz)).level, Level::Ok);
    }

    #[test]
    fn shm_and_nodes() {
        assert_eq!(judge_shm(Some(1 << 30)).level, Level::Ok);
        assert_eq!(judge_shm(Some(1 << 20)).level, Level::Fail);
        assert_eq!(judge_shm(None).level, Level::Fail);
        let dead = ipc_types::PeerNode {
            name: "controller/arm0".to_string(),
            pid: 42,
            alive: false,
        };
        let c = judge_nodes(&[dead]);
        assert_eq!(c.level, Level::Warn);
        assert!(c.found.contains("controller/arm0 (pid 42)") && c.fix.contains("--clean-nodes"));
        assert_eq!(judge_nodes(&[]).level, Level::Ok);
    }
}
