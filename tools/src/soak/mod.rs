//! `armloop soak --duration D`: the default arm (or a scenario's) in service mode for a long
//! time, its trajectory looped, a fault that a host stall caused re-armed and any other fault
//! ending the soak; per window the controller's wake-up percentiles, deadline misses,
//! skipped releases and frames lost (each explained); RSS, /dev/shm and disk use over time;
//! the loops' heap allocations. Writes `soak-report.json` and `soak-report.md` (README, Soak);
//! `tools/measure/soak.sh` runs it under stress-ng.

pub mod judge;
pub mod report;
pub mod run;
pub mod sample;
pub mod track;
pub mod watch;

use std::path::PathBuf;
use std::process::ExitCode;

/// What to soak.
#[derive(Debug, Clone)]
pub struct SoakRequest {
    pub duration_s: f64,
    /// The soak folder (the arm's run folder is `<out>/run`); default runs/<UTC timestamp>.
    pub out: Option<PathBuf>,
    pub scenario: Option<PathBuf>,
    pub window_s: f64,
    /// Seconds between resource samples.
    pub sample_s: f64,
    /// The run folder may use at most this much disk ("disk bounded").
    pub disk_limit_bytes: u64,
}

/// Default resource sample interval (s).
pub const SAMPLE_S: f64 = 2.0;
/// Default disk limit of the run folder (MiB). ASSUMPTION: an arm's run folder under
/// rotation stays far below it; without rotation `telemetry.csv` grows ~0.2 MB/s at 1 kHz and
/// passes it within the hour, which is the unbounded growth this verdict is there to catch.
pub const DISK_LIMIT_MIB: u64 = 512;

/// A duration like `90`, `20s`, `10m` or `1h` (seconds when no unit is given).
pub fn parse_duration(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let (num, scale) = match t.char_indices().last() {
        Some((i, 's')) => (&t[..i], 1.0),
        Some((i, 'm')) => (&t[..i], 60.0),
        Some((i, 'h')) => (&t[..i], 3600.0),
        _ => (t, 1.0),
    };
    match num.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v * scale),
        _ => Err(format!(
            "`{text}` is not a duration: use seconds or a number with s, m or h (20s, 10m, 1h)"
        )),
    }
}

/// `armloop soak`: runs the soak, prints its summary; exit 0 when every verdict passes, 1 when
/// one fails, 2 when the soak could not run.
pub fn command(req: &SoakRequest) -> ExitCode {
    let stop = match armloop_rt::install_termination_flag() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("armloop soak: {e}");
            return ExitCode::from(2);
        }
    };
    match run::run(req, &stop) {
        Ok(o) => {
            print!(
                "{}",
                report::summary(&o.report, &o.dir.display().to_string())
            );
            if o.report.pass {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Err(e) => {
            eprintln!("armloop soak: {e}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::parse_duration;

    #[test]
    fn durations_take_seconds_minutes_and_hours() {
        assert_eq!(parse_duration("20s"), Ok(20.0));
        assert_eq!(parse_duration("10m"), Ok(600.0));
        assert_eq!(parse_duration("1h"), Ok(3600.0));
        assert_eq!(parse_duration("90"), Ok(90.0));
        assert_eq!(parse_duration("1.5m"), Ok(90.0));
        assert!(parse_duration("0s").is_err());
        assert!(parse_duration("ten").is_err());
        assert!(parse_duration("").is_err());
    }
}
