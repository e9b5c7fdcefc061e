#!/usr/bin/env python3
"""Reads armloop's .hlog interval logs with HdrHistogram's Python log reader (PyPI package
`hdrhistogram`, module `hdrh`) and prints, per file, the intervals, the values and the merged
percentiles, so they can be compared with `armloop report DIR`.

Usage: python3 tools/scripts/verify_hlog.py RUN_DIR/*.hlog
Output, one line per file:  <file>: <n> intervals, <count> values, p50 <us> us, p99 <us> us, max <us> us
(percentiles follow hdrh's rounding, which may pick a neighbouring sample in a sparse tail).
"""
import sys

from hdrh.histogram import HdrHistogram
from hdrh.log import HistogramLogReader


def main(paths):
    for path in paths:
        acc = HdrHistogram(1, 60 * 10**9, 3)
        reader = HistogramLogReader(path, acc)
        n = total = 0
        while True:
            h = reader.get_next_interval_histogram()
            if h is None:
                break
            n += 1
            total += h.get_total_count()
            acc.add(h)
        print(
            f"{path}: {n} intervals, {total} values, "
            f"p50 {acc.get_value_at_percentile(50) / 1000:.1f} us, "
            f"p99 {acc.get_value_at_percentile(99) / 1000:.1f} us, "
            f"max {acc.get_max_value() / 1000:.1f} us"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
