#!/usr/bin/env bash
# Runs every fuzz target (`cargo fuzz list`) for SECONDS each (default 60), seeded with the
# shipped scenario and arm files, and prints per target the command it ran and libFuzzer's
# final figures (executions, coverage). Exits non-zero on the first finding or build failure,
# showing its output. Needs cargo-fuzz (`cargo install cargo-fuzz`). cargo-fuzz passes
# nightly-only rustc flags (-Zsanitizer=address); RUSTC_BOOTSTRAP=1 lets the stable toolchain
# accept them, so no nightly toolchain is needed.
set -euo pipefail
cd "$(dirname "$0")"
secs=${1:-60}
export RUSTC_BOOTSTRAP=1
mkdir -p corpus/scenario_parse corpus/arm_parse
cp ../scenarios/*.toml corpus/scenario_parse/
cp ../scenarios/arms/*.toml corpus/arm_parse/
log=$(mktemp)
trap 'rm -f "$log"' EXIT
for t in $(cargo fuzz list); do
  mkdir -p "corpus/$t"
  cmd=(cargo fuzz run "$t" "corpus/$t" -- -max_total_time="$secs" -print_final_stats=1)
  echo "== fuzz $t for ${secs} s: RUSTC_BOOTSTRAP=1 ${cmd[*]}"
  if ! "${cmd[@]}" >"$log" 2>&1; then
    tail -n 60 "$log"
    echo "== fuzz $t FAILED (a finding is saved under fuzz/artifacts/$t/)"
    exit 1
  fi
  # libFuzzer's last status line (cov: edges, ft: features, corp: corpus) and final counts.
  grep -E '^#[0-9]+[[:space:]]+DONE|^Done [0-9]+ runs|^stat::(number_of_executed_units|new_units_added|peak_rss_mb)' "$log" || tail -n 5 "$log"
done
