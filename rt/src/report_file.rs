//! Writes a report atomically: the JSON goes into a temporary file beside the report, which is
//! then renamed over it, so a reader sees either the old report or the new one, never half.

use crate::error::RtError;
use serde::Serialize;
use std::path::Path;

/// Writes `value` as pretty JSON to `path` through `<path>.tmp` and a rename.
pub fn write_json_atomic(path: &Path, value: &impl Serialize) -> Result<(), RtError> {
    let err = |reason: String| RtError::Output {
        file: path.display().to_string(),
        reason,
    };
    let text = serde_json::to_string_pretty(value).map_err(|e| err(e.to_string()))?;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, text).map_err(|e| err(format!("cannot write {}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(|e| err(format!("cannot rename its temporary file: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_is_replaced_whole() {
        let d = std::env::temp_dir().join(format!("armloop-report-file-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("r.json");
        write_json_atomic(&p, &vec![1, 2]).unwrap();
        write_json_atomic(&p, &vec![3]).unwrap();
        let v: Vec<u32> = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        assert_eq!(v, vec![3]);
        assert!(!d.join("r.json.tmp").exists());
        std::fs::remove_dir_all(&d).unwrap();
    }
}
