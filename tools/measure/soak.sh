#!/usr/bin/env bash
# soak.sh: issue 13's soak under load. Builds release, starts stress-ng on both cores (normal
# priority, nice 0, SCHED_OTHER: 2 CPU workers, 1 memory worker cycling 256 MiB, 1 I/O worker
# writing and reading 64 MiB files in a temporary folder), runs `armloop soak --duration
# DURATION` (the default arm in service mode, its trajectory looped, host-stall faults
# re-armed; README, Soak) and stops stress-ng on every exit. Prints where the report is; the
# exit code is the soak's (0: every verdict passed, 1: one failed, 2: it could not run).
#
# Usage: [SKIP_BUILD=1] tools/measure/soak.sh DURATION [armloop soak flags: --out DIR --window 10m ...]
#        e.g. tools/measure/soak.sh 1h        (as root, for SCHED_FIFO and mlockall)
set -euo pipefail
cd "$(dirname "$0")/../.."
if [[ $# -lt 1 || $1 == -* ]]; then
    echo "usage: tools/measure/soak.sh DURATION [--out DIR] [--window 10m] [--scenario FILE]" >&2
    exit 2
fi
duration=$1
shift
if ! command -v stress-ng >/dev/null; then
    echo "soak.sh: installing stress-ng" >&2
    if command -v apt-get >/dev/null && [[ $(id -u) -eq 0 ]]; then
        apt-get install -y stress-ng >/dev/null
    else
        echo "soak.sh: stress-ng not found; install it (Debian/Ubuntu: apt-get install stress-ng)" >&2
        exit 2
    fi
fi
[[ -n ${SKIP_BUILD:-} ]] || cargo build --release --quiet --bins
out=""
for ((i = 1; i <= $#; i++)); do
    if [[ ${!i} == --out ]]; then
        j=$((i + 1))
        out=${!j:-}
    fi
done
extra=()
if [[ -z $out ]]; then
    out=runs/soak-$(date -u +%Y%m%dT%H%M%SZ)
    extra=(--out "$out")
fi
scratch=$(mktemp -d /tmp/soak-stress.XXXXXX)
stress_pid=""
stop_stress() {
    if [[ -n $stress_pid ]]; then
        # Its own session (setsid): the whole group, workers included.
        kill -TERM -- "-$stress_pid" 2>/dev/null || true
        wait "$stress_pid" 2>/dev/null || true
        stress_pid=""
    fi
    rm -rf "$scratch"
}
trap stop_stress EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
# --timeout: a backstop should the trap never run (the soak's length plus 10 minutes).
secs=$(awk -v t="$duration" 'BEGIN { s = 1; u = substr(t, length(t))
    if (u == "h") s = 3600; else if (u == "m") s = 60
    printf "%d", (t + 0) * s + 600 }')
setsid stress-ng --taskset 0,1 --cpu 2 --vm 1 --vm-bytes 256M --hdd 1 --hdd-bytes 64M \
    --temp-path "$scratch" --timeout "${secs}s" --quiet &
stress_pid=$!
echo "soak.sh: stress-ng pid $stress_pid on cores 0,1: 2 cpu, 1 vm (256 MiB), 1 hdd (64 MiB) workers" >&2
rc=0
target/release/armloop soak --duration "$duration" "${extra[@]}" "$@" || rc=$?
stop_stress
echo "soak.sh: report in $out/soak-report.md (and soak-report.json); soak exit code $rc"
exit "$rc"
