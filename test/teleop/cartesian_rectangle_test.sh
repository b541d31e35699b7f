#!/usr/bin/env bash
# End to end: the operator's station, the daemon and the simulated plant as separate processes, as
# on the machine: exc-sim behind a cannelloni UDP bus, excavatord on its other end, exc-teleop
# sending signed Cartesian teleop over LCM udpm, all inside a private network namespace. A
# recorder (teleop_recorder --passive) logs the commands and the plant's truth (EXC_SIM_TRUTH) on
# one clock. Judged by the plant's truth:
#  - a rectangle driven in Cartesian mode (in 0.6 m, up 0.4 m, out 0.6 m, down 0.4 m at
#    0.25 m/s, bucket lock on) moves the true tip along a rectangle: along each side at least 60 %
#    of the commanded travel and across it at most 40 % of it, the path within 0.1 m of the
#    commanded rectangle on average and 0.25 m at worst, back within 0.3 m of the start. These
#    bounds are the daemon's Cartesian controller's own accuracy on the uncalibrated machine file
#    with margin (exc-bench teleop, docs/RESULTS.md section 11: mean 0.057 m, max 0.20 m,
#    closure 0.35 m), not the station's: this test is about the chain station -> daemon -> plant;
#  - releasing the deadman with the stick still deflected: exc-teleop sends the released sample at
#    once; the daemon is neutral (EXC_STATE duties 0) within a quarter of the shipped teleop
#    timeout (0.2 s, so the stop is not the timeout's), and the true tip is at rest (below
#    0.02 m/s for 0.3 s) within 0.5 s. The rest of the stop is the plant's own (valve dead time,
#    spool lag, a settling tail: 0.26-0.37 s from neutral on ze205e; docs/TELEOP.md "Stopping"),
#    so at rest within the 0.2 s timeout is not physically possible.
# The figures are printed (rectangle_mean_tip_error_m, ..., deadman_stop_s,
# deadman_release_to_neutral_s, deadman_speed_down_90pct_s, plant_open_loop_stop_s).
# usage: cartesian_rectangle_test.sh BUILD_DIR SOURCE_DIR TELEOP_RECORDER      (77 = skipped)
set -euo pipefail
build=$1
src=$2
recorder=$3
. "$(dirname "$0")/../support/netns.sh"
exc_netns_enter bash "$@"
url=$EXC_UDPM_URL
tmp=$(mktemp -d -t exc_teleop_e2e.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  for f in daemon sim teleop; do echo "--- $f"; tail -20 "$tmp/$f.log" 2>/dev/null || true; done
  exit 1
}
teleop=$build/src/teleop/exc-teleop
# As daemon.multiprocess_cannelloni_udpm: the machine file's sensor and PLC-status timing rules
# widened for a shared CI host (each rule stays active). The teleop timeout is the shipped one.
sed -e 's/^\(  sensor_stale_periods:\) 2.5/\1 15/' \
    -e 's/^\(  status_timeout_s:\) 0.1/\1 0.3/' \
    "$src/config/machines/ze205e.yaml" > "$tmp/machine.yaml"
timeout_s=$(sed -n 's/^  teleop_timeout_s: \([0-9.]*\).*/\1/p' "$tmp/machine.yaml")
[ -n "$timeout_s" ] || fail "no teleop_timeout_s in the machine file"
"$teleop" keygen "$tmp/key" > /dev/null
# Axis 0.5 = 0.25 m/s (the Cartesian controller's max_task_velocity is 0.5 m/s at axis 1).
cat > "$tmp/rectangle.txt" <<'SCRIPT'
# t_s mode x z bucket lock deadman
0.0  c  0    0    0 1 1
1.0  c -0.5  0    0 1 1
3.4  c  0    0.5  0 1 1
5.0  c  0.5  0    0 1 1
7.4  c  0   -0.5  0 1 1
9.0  c  0    0    0 1 1
10.0 c  0.5  0    0 1 1
11.0 c  0.5  0    0 1 0
13.0 c  0    0    0 1 0
SCRIPT

run_once() {
  rm -f "$tmp"/*.log "$tmp"/*.csv
  local rt=""
  chrt -f 70 true 2>/dev/null && rt="chrt -f 70"
  "$recorder" --passive --lcm "$url" --key "$tmp/key" --out "$tmp/cmd.csv" --truth-out "$tmp/truth.csv" \
    --state-out "$tmp/state.csv" --duration 25 > "$tmp/rec.log" 2>&1 &
  $rt "$build/sim/exc-sim" --bus cannelloni:127.0.0.1:21000:21001 --duration 22 --lcm "$url" > "$tmp/sim.log" 2>&1 &
  "$build/src/daemon/excavatord" --bus cannelloni:127.0.0.1:21001:21000 --lcm "$url" --key "$tmp/key" \
    --machine "$tmp/machine.yaml" --realtime=try --duration 20 --status-interval 1 > "$tmp/daemon.log" 2>&1 &
  local daemon=$!
  sleep 1.0
  "$teleop" --lcm "$url" --key "$tmp/key" --client-id op task enable >> "$tmp/teleop.log" 2>&1 || fail "task enable"
  "$teleop" --lcm "$url" --key "$tmp/key" --client-id op --script "$tmp/rectangle.txt" >> "$tmp/teleop.log" 2>&1 \
    || fail "exc-teleop --script"
  wait "$daemon" || fail "excavatord exited with $?"
  wait || true
  [ -n "${EXC_E2E_KEEP:-}" ] && cp "$tmp"/*.csv "$EXC_E2E_KEEP"/  # for a look at the traces
  python3 - "$tmp/cmd.csv" "$tmp/truth.csv" "$timeout_s" "$tmp/state.csv" <<'PY'
import csv, math, sys
cmd = [r for r in csv.DictReader(open(sys.argv[1])) if r["channel"] == "EXC_TELEOP"]
truth = [(float(r["t_s"]), float(r["tip_x"]), float(r["tip_z"])) for r in csv.DictReader(open(sys.argv[2]))]
timeout_s = float(sys.argv[3])
if len(truth) < 500 or len(cmd) < 400:
    print(f"too little data: {len(truth)} truth rows, {len(cmd)} commands"); sys.exit(3)
key = lambda r: (r["deadman"], round(float(r["a1"]), 3), round(float(r["a2"]), 3))
# Command phases as they arrived: (start time, (deadman, x, z)).
phases = []
for r in cmd:
    if not phases or key(r) != phases[-1][1]:
        phases.append((float(r["t_s"]), key(r)))
want = [("1", -0.5, 0.0), ("1", 0.0, 0.5), ("1", 0.5, 0.0), ("1", 0.0, -0.5), ("1", 0.0, 0.0), ("1", 0.5, 0.0), ("0", 0.5, 0.0)]
seq = [p[1] for p in phases]
i0 = next(i for i in range(len(seq)) if seq[i:i + len(want)] == want)
t = [phases[i0 + k][0] for k in range(len(want))]
def tip(at):  # truth nearest to a time
    return min(truth, key=lambda s: abs(s[0] - at))[1:]
start = tip(t[0])
# The commanded rectangle from the true start (in, up, out, down).
legs = [(-0.6, 0.0), (0.0, 0.4), (0.6, 0.0), (0.0, -0.4)]
corners = [start]
for dx, dz in legs:
    corners.append((corners[-1][0] + dx, corners[-1][1] + dz))
def seg_dist(p, a, b):
    ax, az = b[0] - a[0], b[1] - a[1]
    s = max(0.0, min(1.0, ((p[0] - a[0]) * ax + (p[1] - a[1]) * az) / (ax * ax + az * az)))
    return math.hypot(p[0] - a[0] - s * ax, p[1] - a[1] - s * az)
path = [s[1:] for s in truth if t[0] <= s[0] <= t[5]]
err = [min(seg_dist(p, corners[k], corners[k + 1]) for k in range(4)) for p in path]
mean_err, max_err = sum(err) / len(err), max(err)
ok = True
for k, (dx, dz) in enumerate(legs):
    a, b = tip(t[k]), tip(t[k + 1])
    got = (b[0] - a[0], b[1] - a[1])
    length = math.hypot(dx, dz)
    along = (got[0] * dx + got[1] * dz) / length
    across = abs(got[0] * dz - got[1] * dx) / length
    good = along >= 0.6 * length and across <= 0.4 * length
    print(f"side {k + 1}: commanded ({dx:+.2f}, {dz:+.2f}) m, true ({got[0]:+.3f}, {got[1]:+.3f}) m {'ok' if good else 'BAD'}")
    ok &= good
closure = math.hypot(tip(t[4])[0] - start[0], tip(t[4])[1] - start[1])
# The deadman released at t[6] with the stick still deflected: when does the true tip stop?
def speed(at, dt=0.05):
    a, b = tip(at - dt), tip(at)
    return math.hypot(b[0] - a[0], b[1] - a[1]) / dt
moving = speed(t[6])
after = [s[0] for s in truth if t[6] <= s[0] <= t[6] + 2.0]
stop = next((x - t[6] for x in after if all(speed(y) < 0.02 for y in after if x <= y <= x + 0.3)), float("inf"))
# The split: release -> the daemon's neutral (EXC_STATE duties all 0), and from there the plant's
# own open-loop stop (valve dead time, spool lag, the arm's inertia) to the same rest criterion.
state = [(float(r["t_s"]), max(abs(float(r["duty1"])), abs(float(r["duty2"])), abs(float(r["duty3"]))))
         for r in csv.DictReader(open(sys.argv[4]))]
neutral_at = next((s[0] for s in state if s[0] >= t[6] and s[1] == 0.0), float("inf"))
to_neutral = neutral_at - t[6]
plant_stop = stop - to_neutral
# 90 % of the speed gone: the true tip below a tenth of its speed at release, for 0.1 s.
slow = next((x - t[6] for x in after
             if all(speed(y, 0.03) < 0.1 * moving for y in after if x <= y <= x + 0.1)), float("inf"))
print(f"rectangle_mean_tip_error_m {mean_err:.4f}")
print(f"rectangle_max_tip_error_m {max_err:.4f}")
print(f"rectangle_closure_error_m {closure:.4f}")
print(f"speed_at_deadman_release_m_s {moving:.3f}")
print(f"deadman_stop_s {stop:.3f} (teleop timeout {timeout_s} s)")
print(f"deadman_release_to_neutral_s {to_neutral:.3f}")
print(f"deadman_speed_down_90pct_s {slow:.3f}")
print(f"plant_open_loop_stop_s {plant_stop:.3f}")
ok &= mean_err <= 0.1 and max_err <= 0.25 and closure <= 0.3
# The stop is the station's and the daemon's, not the timeout's: the daemon is neutral within a
# quarter of its teleop timeout. The arm then comes to rest as the plant's valves let it (dead time,
# spool lag, a slow settling tail): 0.26-0.37 s from neutral on this plant, so "at rest within the
# 0.2 s timeout" is not physically possible; bounded here at 0.5 s (docs/TELEOP.md "Stopping").
ok &= moving > 0.1 and to_neutral <= timeout_s / 4 and stop <= 0.5
sys.exit(0 if ok else 1)
PY
}
for attempt in 1 2 3; do
  rc=0; run_once || rc=$?
  [ "$rc" -eq 0 ] && { echo "PASS"; exit 0; }
  d=$(sed -n 's/.*, late cycles \([0-9]*\),.*/\1/p' "$tmp/daemon.log" 2>/dev/null | tail -1)
  s=$(sed -n 's/.*, \([0-9]*\) overruns$/\1/p' "$tmp/sim.log" 2>/dev/null | tail -1)
  # A run where the host stalled a real-time process (missed cycles) is retried, as in
  # daemon.multiprocess_cannelloni_udpm; any other failure fails at once.
  if [ "$rc" -ne 3 ] && [ "${d:-0}" -eq 0 ] && [ "${s:-0}" -eq 0 ]; then fail "the plant's truth did not follow (see above)"; fi
  echo "attempt $attempt: rc $rc, missed cycles (daemon ${d:-0}, plant ${s:-0}): retrying"
done
fail "three runs in a row were disturbed by the host"
