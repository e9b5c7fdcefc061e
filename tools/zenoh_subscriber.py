#!/usr/bin/env python3
"""Subscribes to one arm's telemetry and events from `armloop bridge` over zenoh and prints
them decoded: telemetry as `telemetry.csv` rows (same columns, same units), events as one JSON
object a line.

Written from the README's "Across machines" section alone (the key expressions, the telemetry
batch layout, the event document), as a second, independent decoder of the bridge's formats.
Needs `eclipse-zenoh` (pip install eclipse-zenoh==1.10.2).

    python3 tools/zenoh_subscriber.py --connect tcp/127.0.0.1:7447 --arm zb1 \
        [--host NAME] [--telemetry FILE] [--events FILE] [--duration S]
"""

import argparse
import json
import signal
import struct
import sys
import threading
import time

import zenoh

MAGIC = b"ALTM"
VERSION = 1
HEADER = struct.Struct("<4sHHII")  # magic, version, frame size, count, lost
FRAME = struct.Struct("<8Q2I13d")  # 8 x u64, 2 x u32, 13 x f64 (t_s then six pairs)
assert HEADER.size == 16 and FRAME.size == 176
JSON_VERSION = 1

CSV_HEADER = (
    "t_s,cycle,q1,q2,dq1,dq2,q1_ref,q2_ref,x,y,x_ref,y_ref,tau1,tau2,"
    "wakeup_latency_us,execution_us,sensor_to_command_us,round_trip_us,"
    "sensor_seq,sensor_status,command_flags"
)


class BadBatch(ValueError):
    pass


def decode_batch(b):
    """The frames of one telemetry batch as dicts; raises BadBatch for what the README says a
    decoder refuses."""
    if len(b) < HEADER.size:
        raise BadBatch(f"{len(b)} bytes, shorter than the 16-byte header")
    magic, version, frame_size, count, lost = HEADER.unpack_from(b, 0)
    if magic != MAGIC:
        raise BadBatch(f"magic {magic!r}, expected {MAGIC!r}")
    if version != VERSION:
        raise BadBatch(f"version {version}, this decoder reads {VERSION}")
    if frame_size != FRAME.size:
        raise BadBatch(f"frame size {frame_size}, expected {FRAME.size}")
    if not 1 <= count <= 256:
        raise BadBatch(f"{count} frames, expected 1..256")
    if len(b) != HEADER.size + count * FRAME.size:
        raise BadBatch(f"{len(b)} bytes, the header says {HEADER.size + count * FRAME.size}")
    frames = []
    for i in range(count):
        v = FRAME.unpack_from(b, HEADER.size + i * FRAME.size)
        (seq, cycle, release_ns, wake_ns, exec_ns, s2c_ns, rt_ns, sensor_seq,
         sensor_status, command_flags) = v[:10]
        (t_s, q1, q2, dq1, dq2, q1r, q2r, x, y, xr, yr, tau1, tau2) = v[10:]
        frames.append({
            "sequence": seq, "cycle": cycle, "release_ns": release_ns,
            "wakeup_latency_ns": wake_ns, "execution_ns": exec_ns,
            "sensor_to_command_ns": s2c_ns, "round_trip_ns": rt_ns,
            "sensor_seq": sensor_seq, "sensor_status": sensor_status,
            "command_flags": command_flags, "t_s": t_s, "q": (q1, q2), "dq": (dq1, dq2),
            "q_ref": (q1r, q2r), "x": (x, y), "x_ref": (xr, yr), "tau": (tau1, tau2),
        })
    return lost, frames


def csv_row(f):
    """One telemetry.csv row: floats as repr (the shortest text that reads back as the same
    double), the latencies in µs as ns / 1000."""
    us = lambda ns: repr(ns / 1000)  # noqa: E731
    cols = [repr(f["t_s"]), str(f["cycle"])]
    for pair in ("q", "dq", "q_ref", "x", "x_ref", "tau"):
        cols += [repr(f[pair][0]), repr(f[pair][1])]
    cols += [us(f["wakeup_latency_ns"]), us(f["execution_ns"]),
             us(f["sensor_to_command_ns"]), us(f["round_trip_ns"])]
    cols += [str(f["sensor_seq"]), str(f["sensor_status"]), str(f["command_flags"])]
    return ",".join(cols)


def decode_event(b):
    doc = json.loads(b.decode("utf-8"))
    if doc.get("version") != JSON_VERSION:
        raise ValueError(f"event version {doc.get('version')}, expected {JSON_VERSION}")
    return doc


def open_out(path):
    return sys.stdout if path == "-" else open(path, "w", encoding="utf-8")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                   help="a bridge (or router) to connect to, e.g. tcp/127.0.0.1:7447")
    p.add_argument("--mode", choices=["peer", "client"], default="peer")
    p.add_argument("--arm", required=True)
    p.add_argument("--host", default="*", help="the bridge's host name (default: any)")
    p.add_argument("--telemetry", default="-", metavar="FILE", help="CSV out (default stdout)")
    p.add_argument("--events", default="-", metavar="FILE", help="JSON lines out (default stdout)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="stop after S seconds (default: at SIGINT/SIGTERM)")
    a = p.parse_args()
    if not a.connect:
        p.error("give at least one --connect ENDPOINT (scouting is off)")

    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(a.mode))
    conf.insert_json5("connect/endpoints", json.dumps(a.connect))
    conf.insert_json5("listen/endpoints", "[]")
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")

    lock = threading.Lock()
    tel = open_out(a.telemetry)
    ev = open_out(a.events)
    with lock:
        tel.write(CSV_HEADER + "\n")
        tel.flush()
    counts = {"frames": 0, "events": 0, "bad": 0, "lost": 0}

    def on_telemetry(sample):
        try:
            lost, frames = decode_batch(sample.payload.to_bytes())
        except BadBatch as e:
            with lock:
                counts["bad"] += 1
                print(f"zenoh_subscriber: {sample.key_expr}: refused: {e}", file=sys.stderr)
            return
        with lock:
            for f in frames:
                tel.write(csv_row(f) + "\n")
            tel.flush()
            counts["frames"] += len(frames)
            counts["lost"] += lost

    def on_event(sample):
        try:
            doc = decode_event(sample.payload.to_bytes())
        except ValueError as e:
            with lock:
                counts["bad"] += 1
                print(f"zenoh_subscriber: {sample.key_expr}: refused: {e}", file=sys.stderr)
            return
        with lock:
            ev.write(json.dumps(doc, sort_keys=True) + "\n")
            ev.flush()
            counts["events"] += 1

    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())

    session = zenoh.open(conf)
    subs = [
        session.declare_subscriber(f"armloop/{a.host}/{a.arm}/telemetry", on_telemetry),
        session.declare_subscriber(f"armloop/{a.host}/{a.arm}/events", on_event),
    ]
    deadline = None if a.duration is None else time.monotonic() + a.duration
    while not done.is_set():
        left = 0.1 if deadline is None else min(0.1, deadline - time.monotonic())
        if left <= 0:
            break
        done.wait(left)
    for s in subs:
        s.undeclare()
    session.close()
    with lock:
        print(f"zenoh_subscriber: {counts['frames']} telemetry frames, {counts['events']} events, "
              f"{counts['bad']} refused, {counts['lost']} lost by the bridge", file=sys.stderr)
        for f in (tel, ev):
            if f is not sys.stdout:
                f.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
