#!/usr/bin/env bash
# excavatord --log end to end, then exc-log, then the log replayed (LCM udpm in a private network
# namespace, as the teleop tests):
#  1. excavatord on its simulator, paced in real time, with --log DIR and a small --log-max-file
#     (so the streams rotate); an operator (exc-teleop) holds the deadman, enables, digs one cycle,
#     then grades;
#  2. exc-log DIR: state.csv holds one row per cycle the daemon's summary counts, seq without a
#     gap; can.csv holds every frame the loop received (the summary's "frames rx") and one PLC
#     command frame per cycle (plus the start-up and shutdown neutral frames); task.csv the enable, dig and
#     grade as sent, reply.csv the daemon's signed answers to them; the truth, the events
#     (mode changes, the task outcomes) and the plots are there;
#  3. the CAN log replayed into a second excavatord (--bus replay:FILE --log DIR2) and exc-log on
#     its log: the daemon's pose estimate from the replayed frames is the logged one (joint angles
#     within 0.001 rad at the median and 0.01 rad at the 95th percentile once aligned in time).
# usage: session_log_e2e_test.sh BUILD_DIR SOURCE_DIR      (77 = skipped)
set -euo pipefail
build=$1
src=$2
# A private network namespace: nothing of this test leaves it (test/support/netns.sh).
. "$(dirname "$0")/../support/netns.sh"
exc_netns_enter bash "$@"
url=$EXC_UDPM_URL
tmp=$(mktemp -d -t exc_session_log.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; [ -n "${EXC_KEEP_TMP:-}" ] || rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  for f in one daemon exclog replay exclog2; do echo "--- $f"; tail -15 "$tmp/$f.log" 2>/dev/null || true; done
  echo "--- events"; head -40 "$tmp"/csv/events.txt 2>/dev/null || true
  exit 1
}
teleop=$build/src/teleop/exc-teleop
daemon=$build/src/daemon/excavatord
exclog=$build/src/daemon/exc-log
# The sensor and cycle timing rules widened for a shared CI host, as the teleop end-to-end tests.
sed -e 's/^\(  sensor_stale_periods:\) 2.5/\1 15/' \
    -e 's/^\(  consecutive_overruns_fault:\) 2 /\1 20 /' -e 's/^\(  status_timeout_s:\) 0.1/\1 0.3/' \
    "$src/config/machines/ze205e.yaml" > "$tmp/machine.yaml"
"$teleop" keygen "$tmp/key" > /dev/null
op=(--lcm "$url" --key "$tmp/key" --client-id op)

# 1. The logged session.
"$daemon" --bus sim --machine "$tmp/machine.yaml" --lcm "$url" --key "$tmp/key" --duration 34 \
  --status-interval 0 --log "$tmp/log" --log-max-file 0.5 > "$tmp/daemon.log" 2>&1 &
pid=$!
sleep 0.7
printf '0 j 0 0 0 0 1\n33 j 0 0 0 0 1\n' > "$tmp/hold.txt"
"$teleop" "${op[@]}" --quiet --script "$tmp/hold.txt" > "$tmp/stream.log" 2>&1 &
sleep 0.5
"$teleop" "${op[@]}" task enable > "$tmp/one.log" 2>&1 || fail "task enable"
"$teleop" "${op[@]}" task dig 6.5 -2.0 0.4 >> "$tmp/one.log" 2>&1 || fail "task dig"
sleep 15
# On a loaded host the dig may still run: the grade is then refused, and logged as sent.
"$teleop" "${op[@]}" task grade 7.0 -2.05 0 3.0 >> "$tmp/one.log" 2>&1 || echo "the grade was refused"
wait "$pid" || fail "excavatord exited $?"
grep -q "summary: session log" "$tmp/daemon.log" || fail "no session log summary"
grep "summary: session log" "$tmp/daemon.log"
[ "$(ls "$tmp"/log/session-*-lcm-*.lcmlog | wc -l)" -ge 2 ] || fail "the LCM log did not rotate at 0.5 MiB"

# 2. exc-log: CSV per channel and plots, checked against the daemon's own counts.
"$exclog" "$tmp/log" --out "$tmp/csv" > "$tmp/exclog.log" 2>&1 || fail "exc-log exited $?"
cat "$tmp/exclog.log"
python3 - "$tmp" <<'PY' || fail "the log does not hold what the session did"
import csv, os, re, sys
tmp = sys.argv[1]
out = os.path.join(tmp, "csv")
summary = open(os.path.join(tmp, "daemon.log")).read()
cycles = int(re.search(r"summary: (\d+) cycles", summary).group(1))
frames_rx = int(re.search(r"frames rx (\d+)", summary).group(1))
rows = lambda n: list(csv.DictReader(open(os.path.join(out, n))))
state, can, task, reply, truth = (rows(n) for n in ("state.csv", "can.csv", "task.csv", "reply.csv", "sim_truth.csv"))
seq = [int(float(r["seq"])) for r in state]
bad = []
if len(state) != cycles:
    bad.append(f"state.csv {len(state)} rows, the daemon ran {cycles} cycles")
if any(b != a + 1 for a, b in zip(seq, seq[1:])):
    bad.append("a gap in EXC_STATE.seq")
commands = sum(1 for r in can if r["id"] == "CFF1027")  # j1939.hpp kPlcCommandId
if not cycles <= commands <= cycles + 4:  # the start-up neutral frame and the shutdown's three
    bad.append(f"{commands} PLC command frames for {cycles} cycles")
if len(can) - commands != frames_rx:
    bad.append(f"can.csv {len(can) - commands} received frames, the daemon counted {frames_rx}")
kinds = [int(float(r["kind"])) for r in task]
for k, name in ((1, "enable"), (4, "dig"), (5, "grade")):
    if k not in kinds:
        bad.append(f"no {name} in task.csv")
accepted = {(int(float(r["seq"])), r["channel"]) for r in reply if r["result"] == "0" and r["channel"] == "EXC_TASK"}
if len(accepted) < 2:  # the enable and the dig (the grade's answer is logged either way)
    bad.append(f"{len(accepted)} task commands answered accepted in reply.csv")
if len({(int(float(r["seq"])), r["channel"]) for r in reply if r["channel"] == "EXC_TASK"}) < 3:
    bad.append("not every task command has its answer in reply.csv")
if len(truth) < 100:
    bad.append(f"sim_truth.csv {len(truth)} rows")
events = open(os.path.join(out, "events.txt")).read()
for want in (" -> dig", "task "):
    if want not in events:
        bad.append(f"events.txt lacks '{want}'")
for png in ("session.png", "tip_path.png", "dig_profile.png", "grade_profile.png"):
    if not os.path.exists(os.path.join(out, png)):
        bad.append(f"no {png}")
print(f"session_log_e2e: {cycles} cycles, {len(state)} states, {len(can)} frames ({commands} commands, "
      f"{frames_rx} received), {len(task)} task commands, {len(reply)} replies, {len(truth)} truths")
for b in bad:
    print("  " + b)
sys.exit(1 if bad else 0)
PY

# 3. The CAN log replayed: the daemon, given the same frames, believes the same pose.
cat "$tmp"/log/session-*-can-*.log > "$tmp/all.can.log"
"$daemon" --bus "replay:$tmp/all.can.log" --machine "$tmp/machine.yaml" --lcm "$url" --duration 33 \
  --status-interval 0 --log "$tmp/log2" > "$tmp/replay.log" 2>&1 || fail "the replay run exited $?"
"$exclog" "$tmp/log2" --out "$tmp/csv2" > "$tmp/exclog2.log" 2>&1 || fail "exc-log on the replay exited $?"
python3 - "$tmp/csv/state.csv" "$tmp/csv2/state.csv" <<'PY' || fail "the replay's pose is not the logged one"
import bisect, csv, math, sys
def load(p):
    rows = [r for r in csv.DictReader(open(p)) if not math.isnan(float(r["tip_x_m"]))]
    t0 = float(rows[0]["time_s"])
    return [(float(r["time_s"]) - t0, [float(r[f"theta_{j}_rad"]) for j in ("boom", "stick", "bucket")]) for r in rows]
a, b = load(sys.argv[1]), load(sys.argv[2])
ta = [t for t, _ in a]
def errors(shift):
    err = []
    for t, th in b:
        k = bisect.bisect_left(ta, t + shift)
        if 0 < k < len(a):
            (t0, x0), (t1, x1) = a[k - 1], a[k]
            w = (t + shift - t0) / (t1 - t0) if t1 > t0 else 0.0
            err.append(max(abs(th[j] - (x0[j] + w * (x1[j] - x0[j]))) for j in range(3)))
    return sorted(err)
# The replay's first valid pose is not at the same instant of the frames as the session's (the
# replay starts when the daemon opens the log): aligned on the shift (10 ms steps, +-1 s) that
# fits best, the pose must then follow the logged one.
shift = min((k * 0.01 for k in range(-100, 101)), key=lambda s: (lambda e: e[len(e) // 2] if e else 9.0)(errors(s)))
err = errors(shift)
p95 = err[int(0.95 * (len(err) - 1))] if err else float("inf")
print(f"replay: {len(err)} states compared at shift {shift:+.2f} s, joint angle difference p50 "
      f"{err[len(err) // 2]:.5f} p95 {p95:.5f} max {err[-1]:.5f} rad" if err else "replay: nothing to compare")
# A loaded host shifts the loop's cycles against the frames in one run and not the other (measured
# p95 4e-5 rad on a quiet host, 0.0036 on a busy one): the bound leaves room for that, not for a
# frame lost or changed.
sys.exit(0 if len(err) > 1000 and err[len(err) // 2] <= 0.001 and p95 <= 0.01 else 1)
PY
echo "PASS"
