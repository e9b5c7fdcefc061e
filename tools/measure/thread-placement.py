#!/usr/bin/env python3
"""thread-placement.py: where the daemons' threads run during a run, and what interrupts the CPUs.

Starts `armloop run --scenario SCENARIO --duration SECONDS`, and between 3 s in and 3 s before the
end reads, for every thread of `controller` and `plant-emulator`: the CPUs it may run on
(Cpus_allowed_list), the CPU it last ran on, its CPU time (ms per second of wall time, from
/proc/<pid>/task/<tid>/schedstat) and its context switches per second; and the interrupts per
second of each CPU from /proc/interrupts (lines above 1/s: the local timer, rescheduling,
function-call and TLB-shootdown IPIs). What README "Timing" -> "Where the wake-up goes" quotes.

Usage: tools/measure/thread-placement.py SCENARIO [SECONDS=16] [OUT=runs/thread-placement]
(as root for the real-time set-up; stdlib only; the release binaries must be built:
`cargo build --release --workspace --bins`). Example, the bench's 10 kHz timer case:
  tools/measure/thread-placement.py runs/bench-.../run0-timer/bench-scenario.toml 16
"""

import glob
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.path.join(ROOT, "target", "release")
DAEMONS = ("controller", "plant-emulator")


def interrupts():
    """{line name: [count per CPU]} of /proc/interrupts."""
    lines = open("/proc/interrupts").read().splitlines()
    ncpu = len(lines[0].split())
    out = {}
    for line in lines[1:]:
        f = line.split()
        counts = [int(x) for x in f[1 : 1 + ncpu] if x.isdigit()]
        if len(counts) == ncpu:
            out[f[0].rstrip(":") + " " + " ".join(f[1 + ncpu :])[:32]] = counts
    return out


def threads():
    """{(daemon, tid): (name, allowed, last cpu, run ns, switches)} of both daemons."""
    out = {}
    for comm in glob.glob("/proc/[0-9]*/comm"):
        try:
            name = open(comm).read().strip()
        except OSError:
            continue
        if name not in DAEMONS:
            continue
        pid = comm.split("/")[2]
        for task in glob.glob(f"/proc/{pid}/task/*"):
            try:
                tname = open(task + "/comm").read().strip()
                run_ns, _, switches = (int(x) for x in open(task + "/schedstat").read().split())
                stat = open(task + "/stat").read()
                last_cpu = stat[stat.rfind(")") + 2 :].split()[36]
                allowed = next(
                    line.split()[1]
                    for line in open(task + "/status").read().splitlines()
                    if line.startswith("Cpus_allowed_list")
                )
            except (OSError, StopIteration):
                continue  # the thread ended meanwhile
            out[(name, task.split("/")[-1])] = (tname, allowed, last_cpu, run_ns, switches)
    return out


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    scenario = sys.argv[1]
    seconds = int(sys.argv[2]) if len(sys.argv) > 2 else 16
    out_dir = sys.argv[3] if len(sys.argv) > 3 else os.path.join(ROOT, "runs", "thread-placement")
    if seconds < 8:
        sys.exit("thread-placement.py: SECONDS must be at least 8 (3 s settle, 3 s tail)")
    run = subprocess.Popen(
        [os.path.join(BIN, "armloop"), "run", "--scenario", scenario,
         "--duration", str(seconds), "--out", out_dir],
        env=dict(os.environ, ARMLOOP_BIN_DIR=BIN),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    time.sleep(3)
    before, irq_before, t0 = threads(), interrupts(), time.monotonic()
    time.sleep(seconds - 6)
    after, irq_after, wall = threads(), interrupts(), time.monotonic() - t0
    code = run.wait()
    if not after:
        sys.exit(f"thread-placement.py: no daemon seen (armloop exited {code})")
    print(f"{'daemon':15s} {'thread':18s} {'allowed':8s} {'last':4s} {'ms/s':>8s} {'switches/s':>11s}")
    for key in sorted(after):
        if key not in before:
            continue
        tname, allowed, last_cpu, run_ns, switches = after[key]
        run0, sw0 = before[key][3], before[key][4]
        print(f"{key[0]:15s} {tname:18s} {allowed:8s} {last_cpu:4s} "
              f"{(run_ns - run0) / 1e6 / wall:8.2f} {(switches - sw0) / wall:11.1f}")
    print("interrupts per second, per CPU:")
    for name, counts in irq_after.items():
        rates = [(c - b) / wall for c, b in zip(counts, irq_before.get(name, counts))]
        if sum(rates) > 1:
            print(f"  {name:44s} " + " ".join(f"{r:9.1f}" for r in rates))
    print(f"armloop run exited {code}; run folder {out_dir}")


if __name__ == "__main__":
    main()
