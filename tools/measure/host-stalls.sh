#!/usr/bin/env bash
# host-stalls.sh: how often, and how long, this host stops a SCHED_FIFO thread.
#
# Runs cyclictest (1 kHz, FIFO 80, memory locked, pinned to one CPU, /dev/cpu_dma_latency held
# at 0 as cyclictest does) RUNS times for SECONDS each and counts the wake-ups later than 5, 10,
# 20 and 50 ms. These figures do not set the defaults of `plant.command_timeout_s` and
# `safety.sensor_stale_s` (the stopping distance does, scenarios/src/schema.rs): they say how
# often this host's stalls exceed them, i.e. how often a run here ends in a correct fault.
#
# Usage: tools/measure/host-stalls.sh [RUNS=3] [SECONDS=60] [CPU=1]   (as root)
set -euo pipefail
runs=${1:-3}
seconds=${2:-60}
cpu=${3:-1}
if ! command -v cyclictest >/dev/null; then
    echo "host-stalls.sh: cyclictest not found (Debian/Ubuntu: apt-get install rt-tests)" >&2
    exit 2
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for i in $(seq 1 "$runs"); do
    # -h 200000: a 1 µs histogram up to 200 ms; later wake-ups are counted as overflows.
    cyclictest -m -p80 -i1000 -D "$seconds" -q -a "$cpu" -h 200000 >"$out/run$i.txt" 2>&1
    awk -v run="$i" -v secs="$seconds" '
        /^[0-9]/ { lat = $1 + 0; n = $2 + 0
                   if (lat > 5000) a += n; if (lat > 10000) b += n
                   if (lat > 20000) c += n; if (lat > 50000) d += n
                   if (n > 0 && lat > mx) mx = lat }
        /Histogram Overflows/ { ov = $NF + 0 }
        END { printf "run %d (%d s): >5 ms %d, >10 ms %d, >20 ms %d, >50 ms %d, over 200 ms %d, max %.1f ms\n",
                     run, secs, a, b, c, d, ov, mx / 1000 }' "$out/run$i.txt"
done
