//! What else the host was doing while the bench measured: the load average at the start and
//! the end of a run, and every other process that used a noticeable share of a CPU in between
//! (from /proc), so that a `bench.json` from another host or another hour can be judged.

use super::arms_proc::{parse_stat_ticks, ticks_per_s};
use super::arms_stats::cpu_pct;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A process counts as busy from this share of one CPU over the run (%).
const BUSY_PERCENT: f64 = 1.0;

/// One other process that was busy during the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BusyProcess {
    pub pid: u32,
    /// Its `comm` (the kernel's name for it, at most 15 characters).
    pub name: String,
    /// Its CPU time over the run's wall time, % of one CPU.
    pub cpu_percent: f64,
}

/// The load seen during one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoadSeen {
    /// /proc/loadavg's 1, 5 and 15 minute averages when the run started and when it ended.
    pub loadavg_start: [f64; 3],
    pub loadavg_end: [f64; 3],
    /// Processes alive at both ends, other than the bench itself, that used at least 1 % of a
    /// CPU, busiest first. The bench's own daemons and cyclictest start and end inside the run
    /// and are not among them.
    pub busy_processes: Vec<BusyProcess>,
}

/// The start of a run: its load average and every process's CPU ticks.
pub struct LoadProbe {
    loadavg: [f64; 3],
    ticks: BTreeMap<u32, (String, u64)>,
    started: std::time::Instant,
}

impl LoadProbe {
    /// Reads /proc now.
    pub fn start() -> Self {
        Self {
            loadavg: read_loadavg(),
            ticks: process_ticks(),
            started: std::time::Instant::now(),
        }
    }

    /// Reads /proc again and says what ran in between.
    pub fn finish(self) -> LoadSeen {
        let wall_s = self.started.elapsed().as_secs_f64().max(1e-3);
        let hz = ticks_per_s();
        let me = std::process::id();
        let mut busy: Vec<BusyProcess> = process_ticks()
            .into_iter()
            .filter(|(pid, _)| *pid != me)
            .filter_map(|(pid, (name, end))| {
                let (_, start) = self.ticks.get(&pid)?;
                let cpu_percent = cpu_pct(*start, end, hz, wall_s)?;
                (cpu_percent >= BUSY_PERCENT).then_some(BusyProcess {
                    pid,
                    name,
                    cpu_percent,
                })
            })
            .collect();
        busy.sort_by(|a, b| b.cpu_percent.total_cmp(&a.cpu_percent));
        LoadSeen {
            loadavg_start: self.loadavg,
            loadavg_end: read_loadavg(),
            busy_processes: busy,
        }
    }
}

fn read_loadavg() -> [f64; 3] {
    parse_loadavg(&std::fs::read_to_string("/proc/loadavg").unwrap_or_default())
}

/// The three averages of /proc/loadavg text (NaN where unreadable).
pub fn parse_loadavg(text: &str) -> [f64; 3] {
    let mut it = text
        .split_whitespace()
        .map(|v| v.parse().unwrap_or(f64::NAN));
    [(); 3].map(|_| it.next().unwrap_or(f64::NAN))
}

/// Every process's name and utime + stime (clock ticks), threads included.
fn process_ticks() -> BTreeMap<u32, (String, u64)> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return BTreeMap::new();
    };
    dir.filter_map(|e| {
        let e = e.ok()?;
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
        parse_stat(&stat).map(|t| (pid, t))
    })
    .collect()
}

/// `comm` and utime + stime of a /proc/<pid>/stat line. The name is in parentheses and may
/// itself hold spaces and parentheses; the ticks are `arms_proc::parse_stat_ticks`'s.
pub fn parse_stat(stat: &str) -> Option<(String, u64)> {
    let open = stat.find('(')?;
    let close = stat.rfind(')')?;
    let name = stat.get(open + 1..close)?.to_string();
    Some((name, parse_stat_ticks(stat)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_lines_with_awkward_names_parse() {
        let line =
            "4242 (my (odd) app) S 1 4242 4242 0 -1 4194560 100 0 0 0 250 50 0 0 20 0 3 0 1000 0 0";
        assert_eq!(parse_stat(line), Some(("my (odd) app".to_string(), 300)));
        assert_eq!(parse_stat("garbage"), None);
    }

    #[test]
    fn loadavg_parses_and_tolerates_nothing() {
        assert_eq!(
            parse_loadavg("0.52 0.31 0.20 2/301 12345\n"),
            [0.52, 0.31, 0.20]
        );
        assert!(parse_loadavg("").iter().all(|v| v.is_nan()));
    }

    #[test]
    fn a_busy_process_of_this_host_is_seen_and_one_started_inside_the_run_is_not() {
        let spin = || {
            std::process::Command::new("sh")
                .args(["-c", "while :; do :; done"])
                .spawn()
                .expect("start sh")
        };
        let mut before = spin();
        std::thread::sleep(std::time::Duration::from_millis(50));
        let probe = LoadProbe::start();
        let mut inside = spin();
        std::thread::sleep(std::time::Duration::from_millis(300));
        let seen = probe.finish();
        for c in [&mut before, &mut inside] {
            let _ = c.kill();
            let _ = c.wait();
        }
        assert!(seen.loadavg_start.iter().all(|v| v.is_finite()));
        let pids: Vec<u32> = seen.busy_processes.iter().map(|p| p.pid).collect();
        assert!(pids.contains(&before.id()), "{:?}", seen.busy_processes);
        assert!(!pids.contains(&inside.id()), "{:?}", seen.busy_processes);
    }
}
