//! A bounded set of files for one output stream (`telemetry.csv`, a `.hlog`, `events.jsonl`):
//! records are appended whole to the open file, which rolls over by size and/or age; at most
//! `keep_files` files are kept and the oldest is deleted past that.
//!
//! Naming is logrotate's: the open file always has the stream's own name (`telemetry.csv`), the
//! one before it `telemetry.1.csv`, then `telemetry.2.csv`, ... (the highest number is the
//! oldest). A rollover flushes the open file, deletes the oldest if the set is full, renames
//! every kept file one number up, and opens a new file that starts with the stream's header.
//! A record never straddles two files, so reading the kept files from the highest number down to
//! the unnumbered one gives contiguous records. Without a limit (batch runs) it is one plain file.

use crate::error::RtError;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// When a stream rolls over and how many files it keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RotationPolicy {
    /// Roll over before a record would take the open file past this many bytes (header
    /// included); `None`: no size limit. A record larger than the limit gets a file of its own.
    pub max_bytes: Option<u64>,
    /// Roll over before a record once the open file is this old (ns); `None`: no age limit.
    pub max_age_ns: Option<u64>,
    /// Files kept at most, the open one included (at least 1).
    pub keep_files: usize,
}

impl Default for RotationPolicy {
    fn default() -> Self {
        Self::UNBOUNDED
    }
}

impl RotationPolicy {
    /// One file, never rolled over (batch runs).
    pub const UNBOUNDED: Self = Self {
        max_bytes: None,
        max_age_ns: None,
        keep_files: 1,
    };

    /// True if some limit makes the stream roll over.
    pub fn rotates(&self) -> bool {
        self.max_bytes.is_some() || self.max_age_ns.is_some()
    }

    /// The most bytes the stream's files hold together (when a size limit is set and no single
    /// record exceeds it).
    pub fn max_total_bytes(&self) -> Option<u64> {
        self.max_bytes.map(|b| b * self.keep_files as u64)
    }
}

/// The name of file number `k` of the stream `file_name`: `k = 0` is `file_name` itself,
/// otherwise the number goes before the extension (`telemetry.csv` → `telemetry.3.csv`).
pub fn rotated_name(file_name: &str, k: usize) -> String {
    if k == 0 {
        return file_name.to_string();
    }
    match file_name.rsplit_once('.') {
        Some((stem, ext)) => format!("{stem}.{k}.{ext}"),
        None => format!("{file_name}.{k}"),
    }
}

/// One output stream written through a bounded set of files.
pub struct RotatingFile {
    dir: PathBuf,
    file_name: String,
    header: Vec<u8>,
    policy: RotationPolicy,
    buffer: usize,
    out: BufWriter<File>,
    /// Bytes in the open file (header included).
    bytes: u64,
    /// Records in the open file.
    records: u64,
    /// CLOCK_MONOTONIC when the open file was opened (ns).
    opened_ns: u64,
    /// Files that exist, the open one included.
    files: usize,
    rollovers: u64,
    deleted: u64,
}

impl RotatingFile {
    /// Creates `dir/file_name` (truncating it), writes `header` into it and removes the
    /// numbered files of an earlier run of the same stream. `buffer`: bytes buffered before a
    /// write reaches the file (flush with [`RotatingFile::flush`]).
    pub fn create(
        dir: &Path,
        file_name: &str,
        header: &[u8],
        policy: RotationPolicy,
        now_ns: u64,
        buffer: usize,
    ) -> Result<Self, RtError> {
        let mut policy = policy;
        policy.keep_files = policy.keep_files.max(1);
        remove_stale(dir, file_name);
        let path = dir.join(file_name);
        let out = open_with_header(&path, header, buffer)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            file_name: file_name.to_string(),
            header: header.to_vec(),
            policy,
            buffer,
            out,
            bytes: header.len() as u64,
            records: 0,
            opened_ns: now_ns,
            files: 1,
            rollovers: 0,
            deleted: 0,
        })
    }

    /// Appends one whole record (a CSV row, a JSON line, an interval line, its newline
    /// included) observed at CLOCK_MONOTONIC `now_ns`, rolling over first if a limit says so.
    pub fn write_record(&mut self, record: &[u8], now_ns: u64) -> Result<(), RtError> {
        if self.records > 0 && self.due(record.len() as u64, now_ns) {
            self.roll_over(now_ns)?;
        }
        self.out
            .write_all(record)
            .map_err(|e| self.error("cannot write", &e))?;
        self.bytes += record.len() as u64;
        self.records += 1;
        Ok(())
    }

    fn due(&self, len: u64, now_ns: u64) -> bool {
        let too_big = self.policy.max_bytes.is_some_and(|m| self.bytes + len > m);
        let too_old = self
            .policy
            .max_age_ns
            .is_some_and(|a| now_ns.saturating_sub(self.opened_ns) >= a);
        too_big || too_old
    }

    fn roll_over(&mut self, now_ns: u64) -> Result<(), RtError> {
        self.out
            .flush()
            .map_err(|e| self.error("cannot flush", &e))?;
        let keep = self.policy.keep_files;
        // A full set first loses its oldest file; then every kept file moves one number up.
        if self.files >= keep {
            let oldest = self.path(keep - 1);
            std::fs::remove_file(&oldest).map_err(|e| self.error("cannot delete", &e))?;
            self.deleted += 1;
            self.files = keep - 1;
        }
        for k in (0..self.files).rev() {
            let (from, to) = (self.path(k), self.path(k + 1));
            std::fs::rename(&from, &to).map_err(|e| self.error("cannot rename", &e))?;
        }
        self.out = open_with_header(&self.path(0), &self.header, self.buffer)?;
        self.files += 1;
        self.bytes = self.header.len() as u64;
        self.records = 0;
        self.opened_ns = now_ns;
        self.rollovers += 1;
        Ok(())
    }

    /// Writes what is buffered into the open file.
    pub fn flush(&mut self) -> Result<(), RtError> {
        self.out.flush().map_err(|e| self.error("cannot flush", &e))
    }

    /// The kept files, oldest first (the open one last).
    pub fn kept_files(&self) -> Vec<PathBuf> {
        (0..self.files).rev().map(|k| self.path(k)).collect()
    }

    /// Rollovers so far.
    pub fn rollovers(&self) -> u64 {
        self.rollovers
    }

    /// Files deleted so far (the oldest, past `keep_files`).
    pub fn deleted(&self) -> u64 {
        self.deleted
    }

    fn path(&self, k: usize) -> PathBuf {
        self.dir.join(rotated_name(&self.file_name, k))
    }

    fn error(&self, what: &str, e: &std::io::Error) -> RtError {
        RtError::Output {
            file: self.path(0).display().to_string(),
            reason: format!("{what}: {e}"),
        }
    }
}

fn open_with_header(path: &Path, header: &[u8], buffer: usize) -> Result<BufWriter<File>, RtError> {
    let err = |e: std::io::Error| RtError::Output {
        file: path.display().to_string(),
        reason: e.to_string(),
    };
    let mut out = BufWriter::with_capacity(buffer, File::create(path).map_err(err)?);
    out.write_all(header).map_err(err)?;
    Ok(out)
}

/// Removes `dir/<stem>.<n>.<ext>` left by an earlier run in the same folder, so that the set
/// holds this run's records only.
fn remove_stale(dir: &Path, file_name: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        if is_numbered(name, file_name) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// True if `name` is file number n ≥ 1 of the stream `file_name`.
pub fn is_numbered(name: &str, file_name: &str) -> bool {
    let (stem, ext) = match file_name.rsplit_once('.') {
        Some((s, e)) => (s, Some(e)),
        None => (file_name, None),
    };
    let Some(rest) = name.strip_prefix(stem).and_then(|r| r.strip_prefix('.')) else {
        return false;
    };
    let number = match ext {
        Some(ext) => match rest.strip_suffix(ext).and_then(|r| r.strip_suffix('.')) {
            Some(n) => n,
            None => return false,
        },
        None => rest,
    };
    !number.is_empty() && number.bytes().all(|b| b.is_ascii_digit()) && number != "0"
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("armloop-rot-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn by_size(max: u64, keep: usize) -> RotationPolicy {
        RotationPolicy {
            max_bytes: Some(max),
            max_age_ns: None,
            keep_files: keep,
        }
    }

    fn row(i: u64) -> Vec<u8> {
        format!("{i},{}\n", "x".repeat((i % 7) as usize)).into_bytes()
    }

    fn listing(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn names_put_the_number_before_the_extension() {
        assert_eq!(rotated_name("telemetry.csv", 0), "telemetry.csv");
        assert_eq!(rotated_name("telemetry.csv", 2), "telemetry.2.csv");
        assert_eq!(rotated_name("events.jsonl", 1), "events.1.jsonl");
        assert_eq!(rotated_name("log", 3), "log.3");
        assert!(is_numbered("telemetry.12.csv", "telemetry.csv"));
        assert!(!is_numbered("telemetry.csv", "telemetry.csv"));
        assert!(!is_numbered("telemetry.0.csv", "telemetry.csv"));
        assert!(!is_numbered("telemetry.x.csv", "telemetry.csv"));
        assert!(!is_numbered("wakeup.1.hlog", "telemetry.csv"));
    }

    #[test]
    fn without_limits_it_is_one_file() {
        let d = dir("one");
        let mut f =
            RotatingFile::create(&d, "t.csv", b"h\n", RotationPolicy::UNBOUNDED, 0, 64).unwrap();
        for i in 0..1000 {
            f.write_record(&row(i), i * 1_000_000_000).unwrap();
        }
        f.flush().unwrap();
        assert_eq!(listing(&d), vec!["t.csv"]);
        assert_eq!(f.rollovers(), 0);
        std::fs::remove_dir_all(&d).unwrap();
    }

    /// Sizes and counts stay within the limits, the oldest files are the ones deleted, every
    /// file starts with the header and no row is lost or split across the kept files.
    #[test]
    fn size_limit_bounds_files_and_keeps_rows_contiguous() {
        let d = dir("size");
        let header = b"i,pad\n";
        let (max, keep) = (64u64, 3usize);
        // A file of an earlier run in the same folder is removed.
        std::fs::write(d.join("t.7.csv"), "old").unwrap();
        let mut f = RotatingFile::create(&d, "t.csv", header, by_size(max, keep), 0, 16).unwrap();
        assert!(!d.join("t.7.csv").exists());
        let n = 500u64;
        for i in 0..n {
            f.write_record(&row(i), 0).unwrap();
            let files = listing(&d);
            assert!(files.len() <= keep, "{files:?}");
        }
        f.flush().unwrap();
        assert_eq!(listing(&d), vec!["t.1.csv", "t.2.csv", "t.csv"]);
        assert!(f.rollovers() > 10);
        assert_eq!(f.deleted(), f.rollovers() + 1 - keep as u64);
        let mut rows = Vec::new();
        for p in f.kept_files() {
            let text = std::fs::read_to_string(&p).unwrap();
            assert!(
                text.len() as u64 <= max,
                "{} is {} bytes",
                p.display(),
                text.len()
            );
            let mut lines = text.lines();
            assert_eq!(
                lines.next(),
                Some("i,pad"),
                "{} starts with its header",
                p.display()
            );
            for l in lines {
                // Whole rows only: the first field, then the padding that goes with it.
                let (i, pad) = l.split_once(',').unwrap();
                let i: u64 = i.parse().unwrap();
                assert_eq!(pad.len() as u64, i % 7, "row {i} is whole");
                rows.push(i);
            }
        }
        // The newest rows survive, contiguous and ending with the last one written.
        assert_eq!(*rows.last().unwrap(), n - 1);
        for w in rows.windows(2) {
            assert_eq!(w[1], w[0] + 1, "no row lost between {} and {}", w[0], w[1]);
        }
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn age_limit_rolls_over_and_an_oversized_record_gets_its_own_file() {
        let d = dir("age");
        let policy = RotationPolicy {
            max_bytes: Some(10),
            max_age_ns: Some(1_000),
            keep_files: 4,
        };
        let mut f = RotatingFile::create(&d, "e.jsonl", b"", policy, 0, 8).unwrap();
        f.write_record(b"a\n", 0).unwrap();
        f.write_record(b"b\n", 999).unwrap();
        assert_eq!(f.rollovers(), 0);
        f.write_record(b"c\n", 1_000).unwrap();
        assert_eq!(f.rollovers(), 1, "1 us old: rolled");
        f.write_record(b"a record longer than ten bytes\n", 1_001)
            .unwrap();
        assert_eq!(f.rollovers(), 2);
        f.write_record(b"d\n", 1_002).unwrap();
        assert_eq!(f.rollovers(), 3);
        f.flush().unwrap();
        let text: Vec<String> = f
            .kept_files()
            .iter()
            .map(|p| std::fs::read_to_string(p).unwrap())
            .collect();
        assert_eq!(
            text,
            vec!["a\nb\n", "c\n", "a record longer than ten bytes\n", "d\n"]
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn keeping_one_file_truncates_it_at_each_rollover() {
        let d = dir("keep1");
        let mut f = RotatingFile::create(&d, "k.csv", b"h\n", by_size(6, 1), 0, 8).unwrap();
        for r in [b"1\n", b"2\n", b"3\n", b"4\n"] {
            f.write_record(r, 0).unwrap();
        }
        f.flush().unwrap();
        assert_eq!(listing(&d), vec!["k.csv"]);
        assert_eq!(
            std::fs::read_to_string(d.join("k.csv")).unwrap(),
            "h\n3\n4\n"
        );
        assert_eq!(f.deleted(), 1);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
