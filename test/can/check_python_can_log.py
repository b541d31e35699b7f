#!/usr/bin/env python3
"""Cross-check our candump -l logs with python-can (Debian python3-can), both directions.

usage: check_python_can_log.py GOLDEN_TOOL LOG JSON WORKDIR

1. LOG was written by our CandumpWriter; python-can's CanutilsLogReader must read the same frames
   (id, format, remote flag, length, data, timestamp to the microsecond) that JSON lists.
2. python-can's CanutilsLogWriter writes those frames again (with its " R"/" T" suffixes); our
   ReplayBus ("GOLDEN_TOOL read") must read them back identically.
"""
import json
import os
import subprocess
import sys

import can


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def compare(where, got, want):
    if len(got) != len(want):
        fail(f"{where}: {len(got)} frames, expected {len(want)}")
    for i, (g, w) in enumerate(zip(got, want)):
        for key in ("id", "extended", "remote", "dlc", "data", "t_us"):
            if g[key] != w[key]:
                fail(f"{where}: frame {i} {key} = {g[key]!r}, expected {w[key]!r} ({w})")


def from_python_can(msg):
    return {
        "id": msg.arbitration_id,
        "extended": bool(msg.is_extended_id),
        "remote": bool(msg.is_remote_frame),
        "dlc": msg.dlc,
        "data": "" if msg.is_remote_frame else bytes(msg.data).hex().upper(),
        "t_us": round(msg.timestamp * 1e6),
    }


def main():
    tool, log, golden_json, workdir = sys.argv[1:5]
    with open(golden_json) as f:
        want = json.load(f)
    if len(want) < 10:
        fail(f"{golden_json}: only {len(want)} frames")
    for w in want:
        if w["remote"]:
            w["data"] = ""

    got = [from_python_can(m) for m in can.CanutilsLogReader(log)]
    compare("python-can reading our log", got, want)

    ours_again = os.path.join(workdir, "python_can_written.log")
    writer = can.CanutilsLogWriter(ours_again, channel="can0")
    for m in can.CanutilsLogReader(log):
        m.is_rx = m.arbitration_id % 2 == 0  # exercise both suffixes
        writer.on_message_received(m)
    writer.stop()
    out = subprocess.run([tool, "read", ours_again], capture_output=True, text=True)
    if out.returncode != 0:
        fail(f"{tool} read {ours_again} exited {out.returncode}: {out.stderr}")
    back = json.loads(out.stdout)
    for b in back:
        if b["remote"]:
            b["data"] = ""
    compare("our ReplayBus reading python-can's log", back, want)
    print(f"ok: {len(want)} frames agree in both directions")


if __name__ == "__main__":
    main()
