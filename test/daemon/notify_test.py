#!/usr/bin/env python3
"""systemd notification of excavatord against a fake NOTIFY_SOCKET: READY=1 arrives once the
loop runs, WATCHDOG=1 arrives at half of WATCHDOG_USEC while the loop is healthy, and stops while
the loop is stalled (SIGSTOP: the same as a hung loop thread, seen from systemd), then resumes.
usage: notify_test.py BUILD_DIR SOURCE_DIR"""
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

build, src = sys.argv[1], sys.argv[2]
tmp = tempfile.mkdtemp(prefix="exc_notify_")
path = os.path.join(tmp, "notify")
sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
sock.bind(path)
sock.settimeout(0.05)

env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC="200000")  # ping every 100 ms
env.pop("WATCHDOG_PID", None)
daemon = subprocess.Popen(
    [os.path.join(build, "src/daemon/excavatord"), "--bus", "sim", "--lcm", "memq://",
     "--machine", os.path.join(src, "config/machines/ze205e.yaml"), "--realtime=ignore",
     "--duration", "6", "--status-interval", "0"],
    env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def collect(seconds):
    """Messages received in the next `seconds`, with their arrival times."""
    out, end = [], time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            out.append((time.monotonic(), sock.recv(4096).decode()))
        except socket.timeout:
            pass
    return out


def pings(msgs):
    return sum(1 for _, m in msgs if "WATCHDOG=1" in m.split("\n"))


failures = []
running = collect(1.5)
if not any("READY=1" in m for _, m in running):
    failures.append("no READY=1 within 1.5 s of start")
if pings(running) < 4:
    failures.append(f"only {pings(running)} WATCHDOG=1 in 1.5 s of a running loop (expected ~14)")

daemon.send_signal(signal.SIGSTOP)  # the loop stalls
time.sleep(0.05)
stalled = collect(1.0)
daemon.send_signal(signal.SIGCONT)
if pings(stalled) != 0:
    failures.append(f"{pings(stalled)} WATCHDOG=1 while the loop was stalled")

resumed = collect(1.5)
if pings(resumed) < 4:
    failures.append(f"watchdog pings did not resume after the stall ({pings(resumed)} in 1.5 s)")

# Keep reading, as systemd does, until the daemon has stopped.
tail = []
deadline = time.monotonic() + 20
while daemon.poll() is None and time.monotonic() < deadline:
    tail += collect(0.2)
if daemon.poll() is None:
    daemon.kill()
    failures.append("excavatord did not stop at the end of --duration")
out = daemon.communicate()[0]
if daemon.returncode != 0:
    failures.append(f"excavatord exited with {daemon.returncode}")
tail += collect(0.1)
if not any("STOPPING=1" in m for _, m in tail):
    failures.append("no STOPPING=1 at shutdown")
print(f"running: {pings(running)} pings, stalled: {pings(stalled)}, resumed: {pings(resumed)}")
if failures:
    print("FAIL:\n  " + "\n  ".join(failures))
    print(out)
    sys.exit(1)
print("ok")
