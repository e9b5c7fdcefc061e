//! The run folder: `runs/<UTC timestamp>/` by default, holding the resolved scenario, the
//! daemons' reports and logs, telemetry and the summary.

use crate::error::ToolError;
use std::path::{Path, PathBuf};

/// `YYYYMMDD-HHMMSS` in UTC, from the system clock (no time-zone database needed).
pub fn utc_timestamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = armloop_rt::civil_from_days(days as i64);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3_600,
        (rem % 3_600) / 60,
        rem % 60
    )
}

/// Creates the run folder: `out` if given, else `runs/<timestamp>` (with a suffix if taken).
pub fn create(out: Option<&Path>) -> Result<PathBuf, ToolError> {
    let dir = match out {
        Some(d) => d.to_path_buf(),
        None => {
            let base = PathBuf::from("runs").join(utc_timestamp());
            let mut dir = base.clone();
            let mut n = 1;
            while dir.exists() {
                dir = PathBuf::from(format!("{}-{n}", base.display()));
                n += 1;
            }
            dir
        }
    };
    std::fs::create_dir_all(&dir).map_err(|e| ToolError::File {
        file: dir.display().to_string(),
        reason: format!("cannot create the run folder: {e}"),
    })?;
    Ok(dir)
}

/// Writes `text` to `dir/name`.
pub fn write(dir: &Path, name: &str, text: &str) -> Result<PathBuf, ToolError> {
    let path = dir.join(name);
    std::fs::write(&path, text).map_err(|e| ToolError::File {
        file: path.display().to_string(),
        reason: e.to_string(),
    })?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_have_the_fixed_shape() {
        let t = utc_timestamp();
        assert_eq!(t.len(), 15, "{t}");
        assert_eq!(&t[8..9], "-");
        assert!(t[..8].chars().all(|c| c.is_ascii_digit()));
        assert!(t.starts_with("20"), "{t}");
    }
}
