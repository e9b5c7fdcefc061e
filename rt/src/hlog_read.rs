//! Reading `.hlog` interval logs back: every interval decoded, merged into one histogram, and
//! per-interval figures for plots over time.

use crate::error::RtError;
use crate::histogram::MAX_TRACKABLE_NS;
use hdrhistogram::serialization::interval_log::{IntervalLogIterator, LogEntry};
use hdrhistogram::serialization::Deserializer;
use hdrhistogram::Histogram;
use std::path::Path;

/// One interval of a log, summarized (values in ns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalSummary {
    /// Start, seconds after the log's BaseTime (or StartTime).
    pub start_s: f64,
    /// Length (s).
    pub len_s: f64,
    /// Values in the interval.
    pub count: u64,
    pub p50_ns: u64,
    pub p99_ns: u64,
    pub max_ns: u64,
}

/// A whole interval log.
#[derive(Debug, Clone)]
pub struct HlogData {
    /// The tag of the intervals (the figure's name), if any.
    pub tag: Option<String>,
    /// StartTime (seconds since the epoch), if the log has one.
    pub start_time_s: Option<f64>,
    /// BaseTime (seconds since the epoch): interval starts count from it, if present.
    pub base_time_s: Option<f64>,
    /// The intervals in file order.
    pub intervals: Vec<IntervalSummary>,
    /// All intervals merged.
    pub total: Histogram<u64>,
}

/// Reads and decodes `path`.
pub fn read_hlog(path: &Path) -> Result<HlogData, RtError> {
    let err = |reason: String| RtError::IntervalLog {
        file: path.display().to_string(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| err(e.to_string()))?;
    let mut total = Histogram::<u64>::new_with_bounds(1, MAX_TRACKABLE_NS, 3)
        .map_err(|e| err(format!("{e:?}")))?;
    let mut deserializer = Deserializer::new();
    let mut data = HlogData {
        tag: None,
        start_time_s: None,
        base_time_s: None,
        intervals: Vec::new(),
        total: total.clone(),
    };
    for entry in IntervalLogIterator::new(&bytes) {
        match entry.map_err(|e| err(format!("not an interval log: {e:?}")))? {
            LogEntry::StartTime(t) => data.start_time_s = Some(t.as_secs_f64()),
            LogEntry::BaseTime(t) => data.base_time_s = Some(t.as_secs_f64()),
            LogEntry::Interval(iv) => {
                let b64 = iv.encoded_histogram();
                let raw = decode_base64(b64)
                    .ok_or_else(|| err("bad base64 in an interval".to_string()))?;
                let h: Histogram<u64> = deserializer
                    .deserialize(&mut raw.as_slice())
                    .map_err(|e| err(format!("cannot decode an interval histogram: {e:?}")))?;
                if data.tag.is_none() {
                    data.tag = iv.tag().map(|t| t.as_str().to_string());
                }
                data.intervals.push(IntervalSummary {
                    start_s: iv.start_timestamp().as_secs_f64(),
                    len_s: iv.duration().as_secs_f64(),
                    count: h.len(),
                    p50_ns: h.value_at_quantile(0.5),
                    p99_ns: h.value_at_quantile(0.99),
                    max_ns: h.max(),
                });
                total
                    .add(&h)
                    .map_err(|e| err(format!("cannot merge an interval: {e:?}")))?;
            }
        }
    }
    data.total = total;
    Ok(data)
}

/// Standard base64 (RFC 4648, with padding), as the interval log uses it.
fn decode_base64(s: &str) -> Option<Vec<u8>> {
    fn val(c: u8) -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    }
    let bytes: Vec<u8> = s.bytes().filter(|b| !b.is_ascii_whitespace()).collect();
    if !bytes.len().is_multiple_of(4) {
        return None;
    }
    let mut out = Vec::with_capacity(bytes.len() / 4 * 3);
    for chunk in bytes.chunks(4) {
        let pad = chunk.iter().rev().take_while(|&&c| c == b'=').count();
        let mut n = 0u32;
        for &c in &chunk[..4 - pad] {
            n = (n << 6) | val(c)?;
        }
        n <<= 6 * pad as u32;
        let b = n.to_be_bytes();
        out.extend_from_slice(&b[1..4 - pad]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interval_log::IntervalRecorder;

    #[test]
    fn base64_decodes_the_rfc_examples() {
        assert_eq!(decode_base64("Zm9vYmFy").unwrap(), b"foobar");
        assert_eq!(decode_base64("Zm9vYg==").unwrap(), b"foob");
        assert_eq!(decode_base64("Zm9vYmE=").unwrap(), b"fooba");
        assert!(decode_base64("Zm9").is_none());
    }

    #[test]
    fn a_written_log_reads_back_with_the_same_counts_and_values() {
        let dir = std::env::temp_dir().join(format!("armloop-hlog-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = crate::HlogOutput::unbounded(&dir, "test");
        let mut r = IntervalRecorder::new(&["wakeup_latency"], 1_000_000_000, out).unwrap();
        // 2.5 s of samples at 1 kHz: 1000 + 1000 + 500 values, one 5 ms outlier.
        for k in 0..2_500u64 {
            let v = if k == 1_234 {
                5_000_000
            } else {
                20_000 + (k % 100) * 100
            };
            r.record(0, 7_000_000_000 + k * 1_000_000, v).unwrap();
        }
        let files = r.finish().unwrap();
        let data = read_hlog(&files[0]).unwrap();
        assert_eq!(data.tag, None, "one figure per file: untagged");
        assert!(data.start_time_s.unwrap() > 1.6e9);
        let counts: Vec<u64> = data.intervals.iter().map(|i| i.count).collect();
        assert_eq!(counts, vec![1_000, 1_000, 500]);
        assert_eq!(data.total.len(), 2_500);
        assert!(data.total.equivalent(data.total.max(), 5_000_000));
        assert!(data.intervals[1].max_ns >= 4_990_000);
        assert!((data.intervals[2].start_s - 2.0).abs() < 1e-9);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_file_that_is_not_a_log_is_an_error_naming_it() {
        let p = std::env::temp_dir().join(format!("armloop-not-hlog-{}.hlog", std::process::id()));
        std::fs::write(&p, "Tag=x,1.0,1.0,1.0,@@@@\n").unwrap();
        let e = read_hlog(&p).unwrap_err().to_string();
        assert!(e.contains(&p.display().to_string()), "{e}");
        std::fs::remove_file(&p).unwrap();
    }
}
