//! HdrHistogram interval logs (`.hlog`, the format of HdrHistogram's `HistogramLogWriter` and
//! `HistogramLogProcessor`): per-interval histograms of each timing figure, recorded on a
//! non-real-time thread from per-cycle samples and written into the run folder interval by
//! interval, as each closes.
//!
//! Memory stays bounded however long the run: only the open interval's histogram is kept; a
//! closed one goes to `<figure>.hlog` at once, through a [`RotatingFile`] (so a service-mode log
//! rolls over and keeps a bounded number of files, each starting with the log header).
//! The log's `StartTime` and `BaseTime` are the wall-clock time of the first interval's start
//! (the same in every file of a figure), and each interval's timestamp is seconds since then
//! (`MaxValueDivisor` 1e6: the max column is in milliseconds, as the Java writer does it).

use crate::error::RtError;
use crate::histogram::MAX_TRACKABLE_NS;
use crate::rotation::{RotatingFile, RotationPolicy};
use crate::NS_PER_S;
use hdrhistogram::serialization::interval_log::IntervalLogWriterBuilder;
use hdrhistogram::serialization::V2DeflateSerializer;
use hdrhistogram::Histogram;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// One interval per second, as HdrHistogram's tools expect by default.
pub const DEFAULT_INTERVAL_NS: u64 = NS_PER_S;

/// The divisor of the max column (ns → ms).
const MAX_VALUE_DIVISOR: f64 = 1e6;

/// Bytes buffered per figure before a write; each interval line is flushed as it is written.
const FILE_BUFFER: usize = 8 * 1024;

/// The file name of a figure's interval log: `<figure>.hlog`.
pub fn hlog_file_name(figure: &str) -> String {
    format!("{figure}.hlog")
}

/// Where and how the logs are written.
#[derive(Debug, Clone)]
pub struct HlogOutput {
    /// The run folder.
    pub dir: PathBuf,
    /// Who recorded (in each file's header).
    pub comment: String,
    /// Rollover and the files kept, per figure.
    pub rotation: RotationPolicy,
}

impl HlogOutput {
    /// One plain file per figure in `dir`, never rolled over (batch runs).
    pub fn unbounded(dir: &Path, comment: &str) -> Self {
        Self {
            dir: dir.to_path_buf(),
            comment: comment.to_string(),
            rotation: RotationPolicy::UNBOUNDED,
        }
    }
}

struct Figure {
    name: String,
    current: Histogram<u64>,
    current_index: u64,
    total: u64,
    /// Opened at the figure's first closed interval (a figure never recorded gets no file).
    file: Option<RotatingFile>,
}

/// Per-interval histograms of several figures, fed with `(time, value)` samples and written
/// to `<dir>/<figure>.hlog` as each interval closes.
pub struct IntervalRecorder {
    interval_ns: u64,
    base_ns: Option<u64>,
    base_wall: SystemTime,
    figures: Vec<Figure>,
    serializer: V2DeflateSerializer,
    output: HlogOutput,
}

fn hist_err(e: impl std::fmt::Debug) -> RtError {
    RtError::Histogram(format!("{e:?}"))
}

impl IntervalRecorder {
    /// A recorder for the named figures (file stems and tags: `a-z 0-9 _`), one interval per
    /// `interval_ns`, writing into `output`.
    pub fn new(figures: &[&str], interval_ns: u64, output: HlogOutput) -> Result<Self, RtError> {
        if interval_ns == 0 {
            return Err(RtError::ZeroPeriod);
        }
        let figures = figures
            .iter()
            .map(|name| {
                Ok(Figure {
                    name: (*name).to_string(),
                    current: Histogram::new_with_bounds(1, MAX_TRACKABLE_NS, 3)
                        .map_err(hist_err)?,
                    current_index: 0,
                    total: 0,
                    file: None,
                })
            })
            .collect::<Result<Vec<_>, RtError>>()?;
        Ok(Self {
            interval_ns,
            base_ns: None,
            base_wall: SystemTime::now(),
            figures,
            serializer: V2DeflateSerializer::new(),
            output,
        })
    }

    /// The figures' names, in the order given to [`IntervalRecorder::new`].
    pub fn figure_names(&self) -> Vec<&str> {
        self.figures.iter().map(|f| f.name.as_str()).collect()
    }

    /// Records `value_ns` of figure number `figure` observed at CLOCK_MONOTONIC `t_ns`.
    /// Samples must come in (roughly) increasing time; a sample older than the open interval
    /// goes into the open interval. Values saturate at [`MAX_TRACKABLE_NS`]. A sample past the
    /// open interval first writes the open interval to the figure's file.
    pub fn record(&mut self, figure: usize, t_ns: u64, value_ns: u64) -> Result<(), RtError> {
        let base = match self.base_ns {
            Some(b) => b,
            None => {
                // Map the monotonic base onto the wall clock once, for StartTime/BaseTime.
                let ago = crate::MonotonicClock::now().saturating_sub(t_ns);
                self.base_wall = SystemTime::now()
                    .checked_sub(Duration::from_nanos(ago))
                    .unwrap_or(SystemTime::UNIX_EPOCH);
                self.base_ns = Some(t_ns);
                t_ns
            }
        };
        let index = t_ns.saturating_sub(base) / self.interval_ns;
        if figure >= self.figures.len() {
            return Err(RtError::Histogram(format!("no figure number {figure}")));
        }
        if index > self.figures[figure].current_index {
            self.close(figure, base)?;
            self.figures[figure].current_index = index;
        }
        let f = &mut self.figures[figure];
        f.current.saturating_record(value_ns.max(1));
        f.total += 1;
        Ok(())
    }

    /// Values recorded so far for figure number `figure`.
    pub fn count(&self, figure: usize) -> u64 {
        self.figures.get(figure).map(|f| f.total).unwrap_or(0)
    }

    /// Writes the open intervals and flushes every file. Returns the open file of every figure
    /// that has one (figures never recorded get no file).
    pub fn finish(&mut self) -> Result<Vec<PathBuf>, RtError> {
        let base = self.base_ns.unwrap_or(0);
        let mut written = Vec::new();
        for i in 0..self.figures.len() {
            self.close(i, base)?;
            if let Some(file) = self.figures[i].file.as_mut() {
                file.flush()?;
                written.push(self.output.dir.join(hlog_file_name(&self.figures[i].name)));
            }
        }
        Ok(written)
    }

    /// Writes figure `i`'s open interval (if it holds a value) as one line of its log.
    fn close(&mut self, i: usize, base_ns: u64) -> Result<(), RtError> {
        let interval_ns = self.interval_ns;
        let f = &mut self.figures[i];
        if f.current.is_empty() {
            return Ok(());
        }
        let start_ns = f.current_index * interval_ns;
        let path = self.output.dir.join(hlog_file_name(&f.name));
        let io_err = |e: &dyn std::fmt::Display| RtError::IntervalLog {
            file: path.display().to_string(),
            reason: e.to_string(),
        };
        let line = interval_line(&f.current, start_ns, interval_ns, &mut self.serializer)
            .map_err(|e| io_err(&e))?;
        let now_ns = base_ns + start_ns + interval_ns;
        if f.file.is_none() {
            let header = log_header(&f.name, &self.output.comment, self.base_wall)
                .map_err(|e| io_err(&e))?;
            f.file = Some(RotatingFile::create(
                &self.output.dir,
                &hlog_file_name(&f.name),
                &header,
                self.output.rotation,
                now_ns,
                FILE_BUFFER,
            )?);
        }
        if let Some(file) = f.file.as_mut() {
            file.write_record(&line, now_ns)?;
            file.flush()?;
        }
        f.current.reset();
        Ok(())
    }
}

/// The header every file of a figure starts with (the format version, who recorded, the
/// start and base times, the max column's divisor).
fn log_header(name: &str, comment: &str, base_wall: SystemTime) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut serializer = V2DeflateSerializer::new();
    let mut builder = IntervalLogWriterBuilder::new();
    builder
        .add_comment("[Histogram log format version 1.3]")
        .add_comment(&format!("[armloop {name}: {comment}, values in ns]"))
        .with_start_time(base_wall)
        .with_base_time(base_wall)
        .with_max_value_divisor(MAX_VALUE_DIVISOR);
    drop(builder.begin_log_with(&mut out, &mut serializer)?);
    Ok(out)
}

/// One interval as a log line (`<start s>,<length s>,<max ms>,<base64>`), written by
/// hdrhistogram's own log writer. Untagged: each file holds one figure, named in its header
/// comment, and HdrHistogram's Java `HistogramLogProcessor` reads only untagged intervals
/// unless told a tag.
fn interval_line(
    h: &Histogram<u64>,
    start_ns: u64,
    len_ns: u64,
    serializer: &mut V2DeflateSerializer,
) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        // A builder with only the divisor: its log starts with that one comment line, which
        // the header of the file already carries.
        let mut builder = IntervalLogWriterBuilder::new();
        builder.with_max_value_divisor(MAX_VALUE_DIVISOR);
        let mut log = builder
            .begin_log_with(&mut out, serializer)
            .map_err(|e| e.to_string())?;
        log.write_histogram(
            h,
            Duration::from_nanos(start_ns),
            Duration::from_nanos(len_ns),
            None,
        )
        .map_err(|e| e.to_string())?;
    }
    let Some(first_newline) = out.iter().position(|&b| b == b'\n') else {
        return Err("the log writer wrote no line".to_string());
    };
    if out.first() != Some(&b'#') {
        return Err("the log writer's first line is not a comment".to_string());
    }
    Ok(out.split_off(first_newline + 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The interval lines of a log: everything but its comments and its column header.
    fn interval_lines(text: &str) -> impl Iterator<Item = &str> {
        text.lines()
            .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
    }

    #[test]
    fn a_zero_interval_is_refused() {
        let out = HlogOutput {
            dir: std::env::temp_dir(),
            comment: String::new(),
            rotation: RotationPolicy::UNBOUNDED,
        };
        assert!(IntervalRecorder::new(&["a"], 0, out).is_err());
    }

    /// A rotated log keeps at most `keep_files` files, each a whole log that the reader
    /// parses, and together they hold the newest intervals, one after the other.
    #[test]
    fn a_rotated_log_is_bounded_and_every_file_reads() {
        let dir = std::env::temp_dir().join(format!("armloop-hlog-rot-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let out = HlogOutput {
            dir: dir.clone(),
            comment: "rotation test".to_string(),
            rotation: RotationPolicy {
                max_bytes: None,
                max_age_ns: Some(5_000_000),
                keep_files: 3,
            },
        };
        // 1 ms intervals (the log's timestamps have ms resolution), 40 of them.
        let mut r = IntervalRecorder::new(&["w"], 1_000_000, out).unwrap();
        for i in 0..400u64 {
            r.record(0, i * 100_000, 100 + i % 50).unwrap();
        }
        r.finish().unwrap();
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        assert_eq!(names, vec!["w.1.hlog", "w.2.hlog", "w.hlog"]);
        let mut starts = Vec::new();
        for name in ["w.2.hlog", "w.1.hlog", "w.hlog"] {
            let text = std::fs::read_to_string(dir.join(name)).unwrap();
            assert!(
                text.starts_with("#[Histogram log format version 1.3]"),
                "{name}"
            );
            let data = crate::read_hlog(&dir.join(name)).unwrap();
            assert!(!data.intervals.is_empty(), "{name}");
            for l in interval_lines(&text) {
                let start: f64 = l.split(',').next().unwrap().parse().unwrap();
                starts.push((start * 1e3).round() as u64);
            }
        }
        assert_eq!(*starts.last().unwrap(), 39);
        for w in starts.windows(2) {
            assert_eq!(w[1], w[0] + 1, "intervals contiguous (ms): {starts:?}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn samples_fall_into_their_intervals() {
        let dir = std::env::temp_dir().join(format!("armloop-hlog-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = HlogOutput {
            dir: dir.clone(),
            comment: "unit test".to_string(),
            rotation: RotationPolicy::UNBOUNDED,
        };
        let mut r = IntervalRecorder::new(&["a", "b", "c"], 1_000, out).unwrap();
        for t in 0..3_500u64 {
            r.record(0, 10_000 + t, 5).unwrap();
        }
        r.record(1, 10_000, 7).unwrap();
        assert_eq!(r.count(0), 3_500);
        assert_eq!(r.count(1), 1);
        assert!(r.record(3, 0, 1).is_err());
        // Three intervals closed so far are already in the file, before the end.
        let early = std::fs::read_to_string(dir.join("a.hlog")).unwrap();
        assert_eq!(interval_lines(&early).count(), 3);
        let files = r.finish().unwrap();
        assert_eq!(files.len(), 2, "c was never recorded: no file");
        let text = std::fs::read_to_string(dir.join("a.hlog")).unwrap();
        assert_eq!(interval_lines(&text).count(), 4, "{text}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
