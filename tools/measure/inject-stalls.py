#!/usr/bin/env python3
"""inject-stalls.py SECONDS [MAX_MS]: stops armloop's daemons the way a hypervisor stalls a vCPU.

Every 100-300 ms, one or two of the live `controller`, `hw-driver` and `plant-emulator`
processes get SIGSTOP for 3 ms to MAX_MS (default 10) and then SIGCONT, for SECONDS. Run it
beside a test or a run to see whether what it checks survives a host's bad minutes (this VM's
hypervisor stalls a vCPU 3-10 ms every few hundred ms, tens of ms on bad minutes). A measuring
aid, not part of any test.
"""
import os
import random
import signal
import subprocess
import sys
import time

NAMES = ["controller", "hw-driver", "plant-emulator"]


def live_pids():
    pids = []
    for name in NAMES:
        out = subprocess.run(["pgrep", "-x", name], capture_output=True, text=True).stdout
        pids += [int(p) for p in out.split()]
    return pids


def signal_all(pids, sig):
    for pid in pids:
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            pass


def main():
    if len(sys.argv) < 2:
        sys.exit("usage: inject-stalls.py SECONDS [MAX_MS]")
    end = time.monotonic() + float(sys.argv[1])
    max_s = (float(sys.argv[2]) if len(sys.argv) > 2 else 10.0) / 1000.0
    while time.monotonic() < end:
        time.sleep(random.uniform(0.1, 0.3))
        pids = live_pids()
        if not pids:
            continue
        victims = random.sample(pids, k=min(len(pids), random.choice([1, 1, 2])))
        signal_all(victims, signal.SIGSTOP)
        try:
            time.sleep(random.uniform(0.003, max(0.003, max_s)))
        finally:
            signal_all(victims, signal.SIGCONT)


if __name__ == "__main__":
    main()
