#!/usr/bin/env python3
"""damon-ab.py: what the kernel's DAMON monitor costs a periodic SCHED_FIFO thread here.

Alternates cyclictest runs (FIFO 80, memory locked, pinned to CPU, /dev/cpu_dma_latency held as
cyclictest does) with every running kdamond on and then off, ROUNDS times, and prints each run's
wake-up p50/p99/p99.9/max and the medians per state. It restores every kdamond's state on exit,
also after an error or Ctrl-C. What README "Timing" -> "Where the wake-up goes" quotes for DAMON.

Usage: tools/measure/damon-ab.py [ROUNDS=5] [SECONDS=10] [INTERVAL_US=100] [CPU=1]
(as root; needs cyclictest: Debian/Ubuntu `apt-get install rt-tests`; stdlib only)
"""

import glob
import os
import shutil
import statistics
import subprocess
import sys

KDAMONDS = "/sys/kernel/mm/damon/admin/kdamonds"


def running_kdamonds():
    """State files of the kdamonds that are on now."""
    out = []
    for state in sorted(glob.glob(f"{KDAMONDS}/[0-9]*/state")):
        if open(state).read().strip() == "on":
            out.append(state)
    return out


def set_state(files, state):
    """Writes `state` where it differs (writing "on" to a running kdamond is EBUSY)."""
    for f in files:
        if open(f).read().strip() != state:
            with open(f, "w") as fh:
                fh.write(state)


def cyclictest(seconds, interval_us, cpu):
    """Wake-up (p50, p99, p99.9, max) in µs of one cyclictest run, from its histogram."""
    buckets = 20000
    out = subprocess.run(
        ["cyclictest", "-m", "-p80", f"-i{interval_us}", f"-D{seconds}", "-q", "-t1",
         f"-h{buckets}", f"-a{cpu}"],
        check=True, capture_output=True, text=True,
    ).stdout
    hist, overflows, maximum = [], 0, 0
    for line in out.splitlines():
        f = line.split()
        if len(f) == 2 and f[0].isdigit():
            hist.append((int(f[0]), int(f[1])))
        elif line.startswith("# Histogram Overflows:"):
            overflows = int(f[3])
        elif line.startswith("# Max Latencies:"):
            maximum = int(f[3])
    total = sum(c for _, c in hist) + overflows

    def q(p):
        need, seen = p * total, 0
        for us, c in hist:
            seen += c
            if seen >= need:
                return us
        return maximum

    return q(0.5), q(0.99), q(0.999), maximum


def main():
    args = [int(a) for a in sys.argv[1:]]
    rounds, seconds, interval_us, cpu = (args + [5, 10, 100, 1][len(args):])[:4]
    if shutil.which("cyclictest") is None:
        sys.exit("damon-ab.py: cyclictest not found (Debian/Ubuntu: apt-get install rt-tests)")
    if os.geteuid() != 0:
        sys.exit("damon-ab.py: needs root (SCHED_FIFO, and DAMON's sysfs state files)")
    on = running_kdamonds()
    if not on:
        sys.exit("damon-ab.py: no kdamond is running on this host: nothing to compare")
    print(f"kdamonds switched: {', '.join(os.path.dirname(f) for f in on)}")
    print(f"cyclictest {seconds} s per run, interval {interval_us} µs, CPU {cpu}; µs p50/p99/p99.9/max")
    results = {"on": [], "off": []}
    try:
        for r in range(rounds):
            for state in ("on", "off"):
                set_state(on, state)
                fig = cyclictest(seconds, interval_us, cpu)
                results[state].append(fig)
                print(f"  round {r + 1} DAMON {state:3s}: " + " / ".join(str(x) for x in fig), flush=True)
    finally:
        set_state(on, "on")
    for state in ("on", "off"):
        cols = list(zip(*results[state]))
        med = [statistics.median(c) for c in cols]
        spread = f"{min(cols[1])}-{max(cols[1])}"
        print(f"DAMON {state:3s} medians: p50 {med[0]}, p99 {med[1]} ({spread}), p99.9 {med[2]}, max {med[3]}")


if __name__ == "__main__":
    main()
