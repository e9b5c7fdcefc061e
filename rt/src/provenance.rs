//! Where a run's outputs come from, carried by every report and `summary.json`: the armloop
//! version, the git commit it was built from (captured by `rt/build.rs`, `unknown` outside a
//! checkout) with its dirty flag, the SHA-256 of the scenario bytes the process read, and the
//! wall-clock start in RFC 3339 UTC.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::time::{SystemTime, UNIX_EPOCH};

/// The provenance block of a report (README, "The run folder").
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// The workspace version (`CARGO_PKG_VERSION`).
    pub armloop_version: String,
    /// `git rev-parse HEAD` at build time, or `unknown`.
    pub git_commit: String,
    /// True if tracked files had changes at build time.
    pub git_dirty: bool,
    /// SHA-256 (hex) of the scenario bytes this process read (the file, or the built-in text).
    pub scenario_sha256: String,
    /// When this process started (RFC 3339, UTC, ms).
    pub started_utc: String,
}

impl Provenance {
    /// The provenance of a process that read `scenario_bytes` and started at `started`.
    pub fn new(scenario_bytes: &[u8], started: SystemTime) -> Self {
        Self {
            armloop_version: env!("CARGO_PKG_VERSION").to_string(),
            git_commit: env!("ARMLOOP_GIT_COMMIT").to_string(),
            git_dirty: env!("ARMLOOP_GIT_DIRTY") == "1",
            scenario_sha256: sha256_hex(scenario_bytes),
            started_utc: rfc3339_utc(started),
        }
    }
}

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `t` as RFC 3339 UTC with milliseconds (`2026-12-17T05:51:42.123Z`); times before the epoch
/// show as the epoch.
pub fn rfc3339_utc(t: SystemTime) -> String {
    let d = t.duration_since(UNIX_EPOCH).unwrap_or_default();
    let secs = d.as_secs();
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, day) = civil_from_days(days as i64);
    format!(
        "{y:04}-{m:02}-{day:02}T{:02}:{:02}:{:02}.{:03}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60,
        d.subsec_millis()
    )
}

/// Days since 1970-01-01 → (year, month, day), proleptic Gregorian (H. Hinnant's
/// `civil_from_days`): every date armloop writes (reports, run folder names, calibration
/// marks) comes from here, with no time-zone database.
pub fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_hash_is_sha256() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn civil_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(civil_from_days(20_804), (2026, 12, 17));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }

    #[test]
    fn times_are_rfc3339_utc() {
        assert_eq!(rfc3339_utc(UNIX_EPOCH), "1970-01-01T00:00:00.000Z");
        // 2024-02-29 12:34:56.789 UTC (a leap day) is 1709210096.789 s after the epoch.
        let t = UNIX_EPOCH + Duration::from_millis(1_709_210_096_789);
        assert_eq!(rfc3339_utc(t), "2024-02-29T12:34:56.789Z");
        let t = UNIX_EPOCH + Duration::from_secs(1_798_761_599);
        assert_eq!(rfc3339_utc(t), "2026-12-31T23:59:59.000Z");
    }

    #[test]
    fn the_commit_is_known_or_unknown() {
        let p = Provenance::new(b"", UNIX_EPOCH);
        assert!(
            p.git_commit == "unknown"
                || (p.git_commit.len() == 40
                    && p.git_commit.bytes().all(|b| b.is_ascii_hexdigit())),
            "{}",
            p.git_commit
        );
        assert_eq!(p.armloop_version, env!("CARGO_PKG_VERSION"));
    }
}
