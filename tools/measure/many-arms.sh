#!/usr/bin/env bash
# many-arms.sh: `armloop bench --arms N` RUNS times for each N, then the fault-isolation run
# (arm 0's plant SIGKILLed half-way) RUNS times, and one line per arm, window and run from each
# bench-arms.json: wake-up p50 / p99 / max (µs), deadline misses, skipped releases, frames
# lost, tracking RMS (mm), CPU % of controller and plant, RSS (MiB) of controller and plant,
# the host's /dev/shm use with the arms up (MiB), the end state. The figures of README "Many
# arms" come from this script.
#
# Usage: [OUT=DIR] [SKIP_BUILD=1] [KILL=0] tools/measure/many-arms.sh [RUNS=3] [SECONDS=30] [ARMS="2 4"]
#        (KILL=0 skips the fault-isolation runs, e.g. for the cost table of 1 2 4 8 arms;
#        installs jq with apt-get when missing and root)
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-3}
secs=${2:-30}
arms=${3:-"2 4"}
out=${OUT:-runs/many-arms-$(date -u +%Y%m%d-%H%M%S)}
kill_runs=${KILL:-1}
if ! command -v jq >/dev/null; then
    if command -v apt-get >/dev/null && [[ $(id -u) -eq 0 ]]; then
        echo "many-arms.sh: installing jq" >&2
        apt-get install -y jq >/dev/null
    else
        echo "many-arms.sh: jq not found; install it (Debian/Ubuntu: apt-get install jq)" >&2
        exit 2
    fi
fi
[[ -n ${SKIP_BUILD:-} ]] || cargo build --release --quiet --bins
mkdir -p "$out"
row() {
    jq -r --arg tag "$1" '(.shm_used_up // null) as $shm | .per_arm[] as $a | $a.windows[] |
        [$tag, $a.arm, .label, (.wakeup_us.p50|floor), (.wakeup_us.p99|floor), (.wakeup_us.max|floor),
         .deadline_misses, .skipped_releases, (.frames_lost // "-"),
         (if .tracking_rms_mm == null then "-" else (.tracking_rms_mm*1000|round/1000) end),
         (if .controller_cpu_pct == null then "-" else (.controller_cpu_pct*10|round/10) end),
         (if .plant_cpu_pct == null then "-" else (.plant_cpu_pct*10|round/10) end),
         (if $a.controller_rss_kib == null then "-" else ($a.controller_rss_kib/1024*10|round/10) end),
         (if $a.plant_rss_kib == null then "-" else ($a.plant_rss_kib/1024*10|round/10) end),
         (if $shm == null then "-" else ($shm/1048576*100|round/100) end),
         $a.final_state + ($a.final_fault | if . == "" then "" else " (" + . + ")" end)]
        | @tsv' "$2"
}
echo -e "run\tarm\twindow\twake50\twake99\twakemax\tmisses\tskipped\tlost\trms_mm\tctl_cpu%\tplant_cpu%\tctl_rss_MiB\tplant_rss_MiB\tshm_MiB\tend"
for n in $arms; do
    for k in $(seq 1 "$runs"); do
        d="$out/arms$n-run$k"
        target/release/armloop bench --arms "$n" --duration "$secs" --out "$d" > "$d.txt"
        row "arms$n-run$k" "$d/bench-arms.json"
    done
    [[ $kill_runs == 0 ]] && continue
    for k in $(seq 1 "$runs"); do
        d="$out/arms$n-kill-run$k"
        target/release/armloop bench --arms "$n" --duration "$secs" --kill-plant 0 \
            --at "$((secs / 2))" --out "$d" > "$d.txt"
        row "arms$n-kill-run$k" "$d/bench-arms.json"
    done
done
