#!/usr/bin/env bash
# chaos.sh: N trials (default 200) that each start the plant-emulator and controller daemons
# and kill (SIGKILL) or freeze (SIGSTOP, then SIGCONT or SIGKILL) one of them at a seeded
# random moment, check from the survivor's own report that it reacted within its bound (the
# controller's sensor_stale; the plant's brake, command_stale, from its driver events), and
# that every next start is clean and nothing is left in /dev/shm, the IPC root
# (ARMLOOP_IPC_ROOT, default /tmp/armloop-ipc/) or /tmp/iceoryx2. Prints the figures and
# writes chaos.json into the output folder. The logic is `armloop chaos` (tools/src/chaos/).
#
# Usage: [SKIP_BUILD=1] tools/measure/chaos.sh [N=200] [--seed S=1] [--out DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=200
if [[ $# -gt 0 && $1 != --* ]]; then
    runs=$1
    shift
fi
[[ -n ${SKIP_BUILD:-} ]] || cargo build --release --quiet --bins
exec target/release/armloop chaos --runs "$runs" "$@"
