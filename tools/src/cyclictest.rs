//! cyclictest (Debian package rt-tests), when installed: run with the bench's period, priority,
//! CPU and duration, and its latency histogram (`-h`, 1 µs buckets) turned into the same
//! percentiles as every other figure.

use crate::error::ToolError;
use armloop_rt::{LatencyHistogram, Percentiles};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Histogram buckets requested from cyclictest (µs); later wake-ups count as overflows.
pub const HIST_MAX_US: u64 = 20_000;

/// `cyclictest` on the PATH, if any.
pub fn find() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("cyclictest"))
        .find(|p| p.is_file())
}

/// What one cyclictest run measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CyclictestRun {
    /// The command line, to repeat it by hand.
    pub command: String,
    pub wakeup_us: Percentiles,
    /// Wake-ups later than [`HIST_MAX_US`] (counted at the reported maximum).
    pub overflows: u64,
}

/// Parses cyclictest's `-q -h N` output of one thread into a histogram (ns).
pub fn parse_histogram(text: &str) -> Result<(LatencyHistogram, u64), String> {
    let mut h = LatencyHistogram::new().map_err(|e| e.to_string())?;
    let mut overflows = 0u64;
    let mut max_us = 0u64;
    let mut buckets = 0usize;
    for line in text.lines() {
        let line = line.trim();
        if let Some(v) = line.strip_prefix("# Histogram Overflows:") {
            overflows = v
                .split_whitespace()
                .next()
                .and_then(|s| s.parse().ok())
                .unwrap_or(0);
        } else if let Some(v) = line.strip_prefix("# Max Latencies:") {
            max_us = v
                .split_whitespace()
                .next()
                .and_then(|s| s.parse().ok())
                .unwrap_or(0);
        } else if !line.starts_with('#') {
            let mut it = line.split_whitespace();
            if let (Some(a), Some(b), None) = (it.next(), it.next(), it.next()) {
                if let (Ok(us), Ok(n)) = (a.parse::<u64>(), b.parse::<u64>()) {
                    buckets += 1;
                    for _ in 0..n {
                        h.record_ns(us * 1_000);
                    }
                }
            }
        }
    }
    if buckets == 0 {
        return Err("no histogram lines in cyclictest's output (was it run with -h?)".to_string());
    }
    for _ in 0..overflows {
        h.record_ns(max_us * 1_000);
    }
    Ok((h, overflows))
}

/// Runs `cyclictest -m -p<priority> -i<period> -D<duration> -q -t1 -a<cpu> -h<max>`.
pub fn run(
    bin: &Path,
    period_us: u64,
    priority: u8,
    cpu: Option<usize>,
    duration_s: u64,
) -> Result<CyclictestRun, ToolError> {
    let mut args = vec![
        "-m".to_string(),
        format!("-p{priority}"),
        format!("-i{period_us}"),
        format!("-D{duration_s}"),
        "-q".to_string(),
        "-t1".to_string(),
        format!("-h{HIST_MAX_US}"),
    ];
    if let Some(c) = cpu {
        args.push(format!("-a{c}"));
    }
    let command = format!("{} {}", bin.display(), args.join(" "));
    let out = Command::new(bin)
        .args(&args)
        .output()
        .map_err(|e| ToolError::Spawn {
            name: "cyclictest".to_string(),
            reason: e.to_string(),
        })?;
    if !out.status.success() {
        return Err(ToolError::RunFailed(format!(
            "`{command}` exited with {}: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let (h, overflows) =
        parse_histogram(&text).map_err(|e| ToolError::RunFailed(format!("`{command}`: {e}")))?;
    Ok(CyclictestRun {
        command,
        wakeup_us: h.percentiles_us(),
        overflows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const OUT: &str = "# /dev/cpu_dma_latency set to 0us\n# Histogram\n000018 000003\n000019 000090\n000020 000006\n000078 000001\n# Total: 000000100\n# Min Latencies: 00018\n# Avg Latencies: 00020\n# Max Latencies: 04317\n# Histogram Overflows: 00002\n# Histogram Overflow at cycle number:\n# Thread 0: 00205 00215\n";

    #[test]
    fn the_histogram_and_its_overflows_are_read() {
        let (h, overflows) = parse_histogram(OUT).unwrap();
        assert_eq!(overflows, 2);
        assert_eq!(h.count(), 102);
        let p = h.percentiles_us();
        assert!((p.p50 - 19.0).abs() < 0.1, "{p:?}");
        assert!((p.max - 4317.0).abs() < 5.0, "{p:?}");
    }

    #[test]
    fn output_without_a_histogram_is_an_error() {
        assert!(
            parse_histogram("T: 0 ( 1) P:80 I:1000 C: 10 Min: 1 Act: 2 Avg: 3 Max: 4").is_err()
        );
    }
}
