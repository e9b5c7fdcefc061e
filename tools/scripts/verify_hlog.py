import sys
from hdrh.log import HistogramLogReader
from hdrh.histogram import HdrHistogram
for path in sys.argv[1:]:
    acc = HdrHistogram(1, 60 * 10**9, 3)
    r = HistogramLogReader(path, acc)
    n = 0; total = 0
    while True:
        h = r.get_next_interval_histogram()
        if h is None: break
        n += 1; total += h.get_total_count(); acc.add(h)
    print(f"{path}: {n} intervals, {total} values, p50 {acc.get_value_at_percentile(50)/1000:.1f} us, p99 {acc.get_value_at_percentile(99)/1000:.1f} us, max {acc.get_max_value()/1000:.1f} us")
