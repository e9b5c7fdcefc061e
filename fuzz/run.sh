#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 60), seeded with the shipped scenario and
# arm files. Needs cargo-fuzz (`cargo install cargo-fuzz`); RUSTC_BOOTSTRAP lets the stable
# toolchain build with the sanitizer flags cargo-fuzz uses.
set -euo pipefail
cd "$(dirname "$0")"
secs=${1:-60}
mkdir -p corpus/scenario_parse corpus/arm_parse corpus/frame_validate
cp ../scenarios/*.toml corpus/scenario_parse/
cp ../scenarios/arms/*.toml corpus/arm_parse/
for t in frame_validate scenario_parse arm_parse; do
  echo "== $t for ${secs}s"
  RUSTC_BOOTSTRAP=1 cargo fuzz run "$t" "corpus/$t" -- -max_total_time="$secs" -print_final_stats=1 2>&1 | tail -n 12
done
