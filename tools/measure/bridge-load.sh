#!/usr/bin/env bash
# bridge-load.sh: issue 14's "the bridge cannot slow the loop". Alternating runs of one arm
# (`armloop run --duration SECONDS`: the default scenario at 1 kHz under the arm name `zbl`,
# in a private iceoryx2 root), A without and B with `armloop bridge --telemetry-hz all`
# subscribed to its telemetry and a remote view pulling that telemetry through zenoh
# (`armloop monitor --zenoh ... --once --json` in a loop, on this host), PAIRS pairs (A B A B
# ...). Prints each run's controller wake-up p99 (summary.json) and the median and spread
# (min..max) of both sets, then one more run with the bridge killed (-9) half-way: its frames
# lost, deadline misses and events. Every run folder stays under OUT.
#
# Usage: tools/measure/bridge-load.sh [PAIRS=5] [SECONDS=20] [OUT=runs/bridge-load-<UTC>]
#        (as root, for SCHED_FIFO and mlockall; nothing else should run meanwhile)
set -euo pipefail
cd "$(dirname "$0")/../.."
pairs=${1:-5}
secs=${2:-20}
out=${3:-runs/bridge-load-$(date -u +%Y%m%dT%H%M%SZ)}
arm=zbl
port=17447
endpoint=tcp/127.0.0.1:$port
export ARMLOOP_IPC_ROOT=/tmp/armloop-bl/
cargo build --release --quiet --bins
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

p99() { # $1: run folder
    python3 -c 'import json,sys; s=json.load(open(sys.argv[1]+"/summary.json")); print(s["timing"]["wakeup_latency_us"]["p99"])' "$1"
}

run() { # $1: run folder
    "$bin" run --scenario "$out/scenario.toml" --duration "$secs" --out "$1" >"$1.txt" 2>&1 || true
}

: >"$out/p99.tsv"
for ((i = 1; i <= pairs; i++)); do
    run "$out/a$i"
    echo -e "without\t$i\t$(p99 "$out/a$i")" | tee -a "$out/p99.tsv"
    start_bridge "$out/b$i-bridge.log"
    run "$out/b$i"
    stop_bridge
    echo -e "with\t$i\t$(p99 "$out/b$i")" | tee -a "$out/p99.tsv"
done

python3 - "$out/p99.tsv" <<'PY'
import statistics, sys
rows = [l.split("\t") for l in open(sys.argv[1]) if l.strip()]
for kind in ("without", "with"):
    v = sorted(float(r[2]) for r in rows if r[0] == kind)
    print(f"{kind:8s} bridge: wake-up p99 median {statistics.median(v):.1f} us, "
          f"spread {v[0]:.1f}..{v[-1]:.1f} us over {len(v)} runs: {', '.join(f'{x:.1f}' for x in v)}")
PY

# The bridge killed half-way through a run.
start_bridge "$out/kill-bridge.log"
run "$out/kill" &
run_pid=$!
sleep "$(awk -v s="$secs" 'BEGIN { print s / 2 }')"
kill -KILL "$bridge_pid"
wait "$bridge_pid" 2>/dev/null || true
bridge_pid=""
wait "$run_pid"
stop_bridge
python3 - "$out/kill" <<'PY'
import json, sys
s = json.load(open(sys.argv[1] + "/summary.json"))
ev = s["safety"]["events"]
print(f"bridge killed -9 half-way: frames lost {s['ipc']['frames_lost']}, "
      f"deadline misses {s['timing']['deadline_misses']}, wake-up p99 "
      f"{s['timing']['wakeup_latency_us']['p99']:.1f} us, events {len(ev)}"
      + (": " + ", ".join(e["kind"] for e in ev) if ev else ""))
PY
echo "bridge-load.sh: runs in $out"
