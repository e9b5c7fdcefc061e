//! `[output]`: how the run folder stays bounded in a long run: the rollover of
//! `telemetry.csv`, the `.hlog` files and `events.jsonl` (by size and/or age, a number of files
//! kept) and how often the daemons rewrite their reports. Batch runs write one file per stream
//! unless the table asks for rotation; service mode rotates with the defaults below.

use crate::checks::{invalid, positive};
use crate::error::ScenarioError;
use armloop_rt::RotationPolicy;
use serde::{Deserialize, Serialize};

/// Service mode's file size at which a stream rolls over (MB = 10^6 bytes).
/// ASSUMPTION: 32 MB x 8 files bounds telemetry.csv at 256 MB, about 14 min at 1 kHz
/// (about 300 bytes a tracking row, README "The run folder"), and each file still opens in a
/// spreadsheet.
pub const SERVICE_ROTATE_MB: f64 = 32.0;
/// Files kept per stream, the open one included (service mode, and batch runs that rotate).
pub const DEFAULT_KEEP_FILES: u32 = 8;
/// Service mode's report interval (s). ASSUMPTION: often enough for a soak's 10 min
/// windows and a person looking, rare enough that writing it costs nothing.
pub const SERVICE_REPORT_INTERVAL_S: f64 = 10.0;
/// Smallest rollover size (MB): a few rows of telemetry (tests use tiny limits).
pub const MIN_ROTATE_MB: f64 = 0.01;
/// Smallest rollover age (s): the `.hlog` interval.
pub const MIN_ROTATE_S: f64 = 1.0;
/// Smallest report interval (s).
pub const MIN_REPORT_INTERVAL_S: f64 = 0.1;
/// Most files kept per stream.
pub const MAX_KEEP_FILES: u32 = 1000;

/// `[output]` as written (every key optional).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Roll a stream over before its open file passes this size (MB = 10^6 bytes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotate_mb: Option<f64>,
    /// Roll a stream over once its open file is this old (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotate_s: Option<f64>,
    /// Files kept per stream, the open one included; the oldest is deleted past it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keep_files: Option<u32>,
    /// Service mode: the daemons rewrite their reports this often (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report_interval_s: Option<f64>,
}

impl OutputConfig {
    /// True if no key is set (the table is left out when a scenario is written back).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks each key that is set.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let at_least = |field: &str, v: f64, min: f64, unit: &str| {
            positive(file, field, v, unit)?;
            if v < min {
                return Err(invalid(file, field, v, &format!("must be >= {min} {unit}")));
            }
            Ok(())
        };
        if let Some(v) = self.rotate_mb {
            at_least("output.rotate_mb", v, MIN_ROTATE_MB, "MB")?;
        }
        if let Some(v) = self.rotate_s {
            at_least("output.rotate_s", v, MIN_ROTATE_S, "s")?;
        }
        if let Some(v) = self.report_interval_s {
            at_least("output.report_interval_s", v, MIN_REPORT_INTERVAL_S, "s")?;
        }
        if let Some(k) = self.keep_files {
            if !(1..=MAX_KEEP_FILES).contains(&k) {
                return Err(invalid(
                    file,
                    "output.keep_files",
                    k,
                    &format!("must be 1..={MAX_KEEP_FILES}"),
                ));
            }
        }
        Ok(())
    }

    /// The rollover of every stream: the table's limits; in service mode, without a limit
    /// given, [`SERVICE_ROTATE_MB`]; in a batch run without one, a single file.
    pub fn rotation(&self, service: bool) -> RotationPolicy {
        let rotate_mb = match (self.rotate_mb, self.rotate_s, service) {
            (None, None, true) => Some(SERVICE_ROTATE_MB),
            (mb, _, _) => mb,
        };
        let policy = RotationPolicy {
            max_bytes: rotate_mb.map(|mb| (mb * 1e6).round() as u64),
            max_age_ns: self.rotate_s.map(|s| (s * 1e9).round() as u64),
            keep_files: self.keep_files.unwrap_or(DEFAULT_KEEP_FILES) as usize,
        };
        if policy.rotates() {
            policy
        } else {
            RotationPolicy::UNBOUNDED
        }
    }

    /// How often a daemon rewrites its report (ns): service mode only (a batch run writes it
    /// once, at the end).
    pub fn report_interval_ns(&self, service: bool) -> Option<u64> {
        service.then(|| {
            (self.report_interval_s.unwrap_or(SERVICE_REPORT_INTERVAL_S) * 1e9).round() as u64
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_runs_keep_one_file_and_service_mode_rotates() {
        let none = OutputConfig::default();
        assert_eq!(none.rotation(false), RotationPolicy::UNBOUNDED);
        assert_eq!(none.report_interval_ns(false), None);
        let service = none.rotation(true);
        assert_eq!(service.max_bytes, Some(32_000_000));
        assert_eq!(service.keep_files, 8);
        assert_eq!(none.report_interval_ns(true), Some(10_000_000_000));
        let tiny = OutputConfig {
            rotate_mb: Some(0.05),
            rotate_s: Some(2.0),
            keep_files: Some(3),
            report_interval_s: Some(0.5),
        };
        let r = tiny.rotation(false);
        assert_eq!(
            (r.max_bytes, r.max_age_ns, r.keep_files),
            (Some(50_000), Some(2_000_000_000), 3)
        );
        assert_eq!(tiny.report_interval_ns(true), Some(500_000_000));
        // An age limit alone in service mode: no size limit is added.
        let by_age = OutputConfig {
            rotate_s: Some(60.0),
            ..OutputConfig::default()
        };
        assert_eq!(by_age.rotation(true).max_bytes, None);
    }

    #[test]
    fn bad_values_name_their_key() {
        let bad = |o: OutputConfig, key: &str| {
            let e = o.validate("f.toml").unwrap_err().to_string();
            assert!(e.contains(key), "{e}");
        };
        bad(
            OutputConfig {
                rotate_mb: Some(0.0),
                ..Default::default()
            },
            "output.rotate_mb",
        );
        bad(
            OutputConfig {
                rotate_mb: Some(0.001),
                ..Default::default()
            },
            "output.rotate_mb",
        );
        bad(
            OutputConfig {
                rotate_s: Some(f64::NAN),
                ..Default::default()
            },
            "output.rotate_s",
        );
        bad(
            OutputConfig {
                keep_files: Some(0),
                ..Default::default()
            },
            "output.keep_files",
        );
        bad(
            OutputConfig {
                report_interval_s: Some(0.01),
                ..Default::default()
            },
            "output.report_interval_s",
        );
        assert!(OutputConfig::default().validate("f.toml").is_ok());
    }
}
