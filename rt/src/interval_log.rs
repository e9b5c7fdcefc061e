//! HdrHistogram interval logs (`.hlog`, the format of HdrHistogram's `HistogramLogWriter` and
//! `HistogramLogProcessor`): per-interval histograms of each timing figure, recorded on a
//! non-real-time thread from per-cycle samples and written into the run folder at the end.
//!
//! Values are nanoseconds; each closed interval is kept as its V2-deflate encoding (a few hundred
//! bytes), so an hour at one interval per second costs a few MB, not a histogram per second.
//! The log's `StartTime` and `BaseTime` are the wall-clock time of the first interval's start,
//! and each interval's timestamp is seconds since then (`MaxValueDivisor` 1e6: the max column is
//! in milliseconds, as the Java writer does it).

use crate::error::RtError;
use crate::histogram::MAX_TRACKABLE_NS;
use crate::NS_PER_S;
use hdrhistogram::serialization::interval_log::{IntervalLogWriterBuilder, Tag};
use hdrhistogram::serialization::{Deserializer, Serializer, V2DeflateSerializer};
use hdrhistogram::Histogram;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// One interval per second, as HdrHistogram's tools expect by default.
pub const DEFAULT_INTERVAL_NS: u64 = NS_PER_S;

/// The file name of a figure's interval log: `<figure>.hlog`.
pub fn hlog_file_name(figure: &str) -> String {
    format!("{figure}.hlog")
}

struct StoredInterval {
    /// Start, ns after the recorder's base.
    start_ns: u64,
    /// Length (ns).
    len_ns: u64,
    /// V2-deflate encoding of the interval's histogram.
    encoded: Vec<u8>,
}

struct Figure {
    name: String,
    current: Histogram<u64>,
    current_index: u64,
    intervals: Vec<StoredInterval>,
    total: u64,
}

/// Per-interval histograms of several figures, fed with `(time, value)` samples.
pub struct IntervalRecorder {
    interval_ns: u64,
    base_ns: Option<u64>,
    figures: Vec<Figure>,
    serializer: V2DeflateSerializer,
}

fn hist_err(e: impl std::fmt::Debug) -> RtError {
    RtError::Histogram(format!("{e:?}"))
}

impl IntervalRecorder {
    /// A recorder for the named figures (file stems and tags: `a-z 0-9 _`), one interval per
    /// `interval_ns`.
    pub fn new(figures: &[&str], interval_ns: u64) -> Result<Self, RtError> {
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
                    intervals: Vec::new(),
                    total: 0,
                })
            })
            .collect::<Result<Vec<_>, RtError>>()?;
        Ok(Self {
            interval_ns,
            base_ns: None,
            figures,
            serializer: V2DeflateSerializer::new(),
        })
    }

    /// The figures' names, in the order given to [`IntervalRecorder::new`].
    pub fn figure_names(&self) -> Vec<&str> {
        self.figures.iter().map(|f| f.name.as_str()).collect()
    }

    /// Records `value_ns` of figure number `figure` observed at CLOCK_MONOTONIC `t_ns`.
    /// Samples must come in (roughly) increasing time; a sample older than the open interval
    /// goes into the open interval. Values saturate at [`MAX_TRACKABLE_NS`].
    pub fn record(&mut self, figure: usize, t_ns: u64, value_ns: u64) -> Result<(), RtError> {
        let base = *self.base_ns.get_or_insert(t_ns);
        let index = t_ns.saturating_sub(base) / self.interval_ns;
        let interval_ns = self.interval_ns;
        let Some(f) = self.figures.get_mut(figure) else {
            return Err(RtError::Histogram(format!("no figure number {figure}")));
        };
        if index > f.current_index {
            close(f, interval_ns, &mut self.serializer)?;
            f.current_index = index;
        }
        f.current.saturating_record(value_ns.max(1));
        f.total += 1;
        Ok(())
    }

    /// Values recorded so far for figure number `figure`.
    pub fn count(&self, figure: usize) -> u64 {
        self.figures.get(figure).map(|f| f.total).unwrap_or(0)
    }

    /// Closes the open intervals and writes `<dir>/<figure>.hlog` for every figure that has a
    /// value (figures never recorded get no file). Returns the files written.
    pub fn write_all(&mut self, dir: &Path, comment: &str) -> Result<Vec<PathBuf>, RtError> {
        let interval_ns = self.interval_ns;
        for f in &mut self.figures {
            close(f, interval_ns, &mut self.serializer)?;
        }
        // Map the monotonic base onto the wall clock once, for StartTime/BaseTime.
        let base_wall = match self.base_ns {
            Some(base) => {
                let ago = crate::MonotonicClock::now().saturating_sub(base);
                SystemTime::now()
                    .checked_sub(Duration::from_nanos(ago))
                    .unwrap_or(SystemTime::UNIX_EPOCH)
            }
            None => SystemTime::now(),
        };
        let mut written = Vec::new();
        for f in &self.figures {
            if f.intervals.is_empty() {
                continue;
            }
            let path = dir.join(hlog_file_name(&f.name));
            write_figure(&path, f, base_wall, comment)?;
            written.push(path);
        }
        Ok(written)
    }
}

fn close(
    f: &mut Figure,
    interval_ns: u64,
    serializer: &mut V2DeflateSerializer,
) -> Result<(), RtError> {
    if f.current.is_empty() {
        return Ok(());
    }
    let mut encoded = Vec::new();
    serializer
        .serialize(&f.current, &mut encoded)
        .map_err(hist_err)?;
    f.intervals.push(StoredInterval {
        start_ns: f.current_index * interval_ns,
        len_ns: interval_ns,
        encoded,
    });
    f.current.reset();
    Ok(())
}

fn write_figure(
    path: &Path,
    f: &Figure,
    base_wall: SystemTime,
    comment: &str,
) -> Result<(), RtError> {
    let io_err = |e: &dyn std::fmt::Display| RtError::IntervalLog {
        file: path.display().to_string(),
        reason: e.to_string(),
    };
    let file = std::fs::File::create(path).map_err(|e| io_err(&e))?;
    let mut out = std::io::BufWriter::new(file);
    let mut serializer = V2DeflateSerializer::new();
    let mut deserializer = Deserializer::new();
    let mut builder = IntervalLogWriterBuilder::new();
    builder
        .add_comment("[Histogram log format version 1.3]")
        .add_comment(&format!("[armloop {}: {}, values in ns]", f.name, comment))
        .with_start_time(base_wall)
        .with_base_time(base_wall)
        .with_max_value_divisor(1e6);
    let mut log = builder
        .begin_log_with(&mut out, &mut serializer)
        .map_err(|e| io_err(&e))?;
    let tag = Tag::new(&f.name);
    for iv in &f.intervals {
        let h: Histogram<u64> = deserializer
            .deserialize(&mut iv.encoded.as_slice())
            .map_err(|e| io_err(&format!("{e:?}")))?;
        log.write_histogram(
            &h,
            Duration::from_nanos(iv.start_ns),
            Duration::from_nanos(iv.len_ns),
            tag,
        )
        .map_err(|e| io_err(&e))?;
    }
    drop(log);
    std::io::Write::flush(&mut out).map_err(|e| io_err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zero_interval_is_refused() {
        assert!(IntervalRecorder::new(&["a"], 0).is_err());
    }

    #[test]
    fn samples_fall_into_their_intervals() {
        let mut r = IntervalRecorder::new(&["a", "b"], 1_000).unwrap();
        for t in 0..3_500u64 {
            r.record(0, 10_000 + t, 5).unwrap();
        }
        r.record(1, 10_000, 7).unwrap();
        assert_eq!(r.count(0), 3_500);
        assert_eq!(r.count(1), 1);
        assert!(r.record(2, 0, 1).is_err());
        let dir = std::env::temp_dir().join(format!("armloop-hlog-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = r.write_all(&dir, "unit test").unwrap();
        assert_eq!(files.len(), 2);
        let text = std::fs::read_to_string(dir.join("a.hlog")).unwrap();
        assert_eq!(
            text.lines().filter(|l| l.starts_with("Tag=a,")).count(),
            4,
            "{text}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
