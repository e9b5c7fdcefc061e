#!/usr/bin/env bash
# bridge-load.sh: issue 14's "the bridge cannot slow the loop". Alternating runs of one arm
# (`armloop run --duration SECONDS`: the default scenario at 1 kHz under the arm name `zbl`,
# in a private iceoryx2 root), ROUNDS rounds of three runs (A B K A B K ...):
#   A  without a bridge;
#   B  with `armloop bridge --telemetry-hz all` subscribed to its telemetry and a remote view
#      pulling that telemetry through zenoh (`armloop monitor --zenoh ... --once --json` in a
#      loop, on this host);
#   K  as B, with the bridge killed (-9) half-way through the run.
# Prints every run's controller wake-up p99, deadline misses, frames lost and safety events
# (summary.json), then for each kind the median and spread (min..max) of p99 and misses, and
# the verdicts: B's and K's median p99 inside A's spread, K's median misses inside A's spread,
# no frame lost and no event in B or K. Exit 0 when every verdict holds, 1 when one does not.
# Every run folder stays under OUT (runs.tsv: one line per run).
#
# Usage: tools/measure/bridge-load.sh [ROUNDS=5] [SECONDS=20] [OUT=runs/bridge-load-<UTC>]
#        (as root, for SCHED_FIFO and mlockall; nothing else should run meanwhile;
#        SKIP_BUILD=1 uses the release binaries as they are)
set -euo pipefail
cd "$(dirname "$0")/../.."
rounds=${1:-5}
secs=${2:-20}
out=${3:-runs/bridge-load-$(date -u +%Y%m%dT%H%M%SZ)}
arm=zbl
port=17447
endpoint=tcp/127.0.0.1:$port
export ARMLOOP_IPC_ROOT=/tmp/armloop-bl/
[[ -n ${SKIP_BUILD:-} ]] || cargo build --release --quiet --bins
bin=target/release/armloop
mkdir -p "$out"
sed "s/^arm_name = \"arm0\"/arm_name = \"$arm\"/" scenarios/default.toml >"$out/scenario.toml"
grep -q "^arm_name = \"$arm\"" "$out/scenario.toml"

bridge_pid=""
viewer_pid=""
stop_bridge() {
    if [[ -n $viewer_pid ]]; then
        kill -TERM -- "-$viewer_pid" 2>/dev/null || true
        wait "$viewer_pid" 2>/dev/null || true
        viewer_pid=""
    fi
    if [[ -n $bridge_pid ]]; then
        kill -TERM "$bridge_pid" 2>/dev/null || true
        wait "$bridge_pid" 2>/dev/null || true
        bridge_pid=""
    fi
}
trap stop_bridge EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

start_bridge() { # $1: log file
    "$bin" bridge --listen "$endpoint" --telemetry-hz all 2>"$1" &
    bridge_pid=$!
    # A remote view that keeps a telemetry subscriber open (its own process group).
    setsid bash -c "while :; do '$bin' monitor --zenoh '$endpoint' '$arm' --once --json >/dev/null 2>&1 || sleep 0.2; done" &
    viewer_pid=$!
}

record() { # $1: kind, $2: round, $3: run folder; appends one line to runs.tsv and prints it
    python3 - "$@" "$out/runs.tsv" <<'PY'
import json, sys
kind, rnd, folder, tsv = sys.argv[1:5]
s = json.load(open(folder + "/summary.json"))
ev = s["safety"]["events"]
row = [kind, rnd, f"{s['timing']['wakeup_latency_us']['p99']:.1f}",
       str(s["timing"]["deadline_misses"]), str(s["ipc"]["frames_lost"]), str(len(ev)),
       ",".join(e["kind"] for e in ev) or "-"]
open(tsv, "a").write("\t".join(row) + "\n")
print(f"{kind:8s} {rnd:>2s}: wake-up p99 {row[2]:>7s} us, deadline misses {row[3]:>4s}, "
      f"frames lost {row[4]}, events {row[5]} {row[6] if ev else ''}")
PY
}

run() { # $1: run folder
    "$bin" run --scenario "$out/scenario.toml" --duration "$secs" --out "$1" >"$1.txt" 2>&1 || true
}

: >"$out/runs.tsv"
half=$(awk -v s="$secs" 'BEGIN { print s / 2 }')
for ((i = 1; i <= rounds; i++)); do
    run "$out/a$i"
    record without "$i" "$out/a$i"

    start_bridge "$out/b$i-bridge.log"
    run "$out/b$i"
    stop_bridge
    record with "$i" "$out/b$i"

    # The bridge killed half-way through the run.
    start_bridge "$out/k$i-bridge.log"
    run "$out/k$i" &
    run_pid=$!
    sleep "$half"
    kill -KILL "$bridge_pid"
    wait "$bridge_pid" 2>/dev/null || true
    bridge_pid=""
    wait "$run_pid"
    stop_bridge
    record killed "$i" "$out/k$i"
done

rc=0
python3 - "$out/runs.tsv" <<'PY' || rc=$?
import statistics, sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1]) if l.strip()]
def col(kind, i):
    return sorted(float(r[i]) for r in rows if r[0] == kind)
stats = {}
for kind in ("without", "with", "killed"):
    p, m = col(kind, 2), col(kind, 3)
    stats[kind] = (p, m)
    print(f"{kind:8s} bridge: wake-up p99 median {statistics.median(p):.1f} us, "
          f"spread {p[0]:.1f}..{p[-1]:.1f} us; deadline misses median {statistics.median(m):g}, "
          f"spread {m[0]:g}..{m[-1]:g}; over {len(p)} runs")
a_p, a_m = stats["without"]
ok = True
def verdict(holds, text):
    global ok
    ok &= holds
    print(("PASS " if holds else "FAIL ") + text)
for kind in ("with", "killed"):
    med = statistics.median(stats[kind][0])
    verdict(a_p[0] <= med <= a_p[-1],
            f"{kind}: median wake-up p99 {med:.1f} us inside the runs without ({a_p[0]:.1f}..{a_p[-1]:.1f})")
med = statistics.median(stats["killed"][1])
verdict(a_m[0] <= med <= a_m[-1],
        f"killed: median deadline misses {med:g} inside the runs without ({a_m[0]:g}..{a_m[-1]:g})")
for kind in ("with", "killed"):
    lost = sum(int(r[4]) for r in rows if r[0] == kind)
    events = sum(int(r[5]) for r in rows if r[0] == kind)
    verdict(lost == 0 and events == 0, f"{kind}: {lost} frames lost, {events} safety events")
sys.exit(0 if ok else 1)
PY
echo "bridge-load.sh: runs in $out"
exit "$rc"
