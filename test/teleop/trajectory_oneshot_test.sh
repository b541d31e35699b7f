#!/usr/bin/env bash
# `exc-teleop task trajectory FILE` end to end: exc-sim behind a cannelloni UDP bus, excavatord on
# its other end, LCM udpm in a private network namespace (as teleop.cartesian_rectangle_e2e). A
# second exc-teleop (--script, same client id) holds the deadman with centred sticks, as an
# operator would while the trajectory runs; the daemon needs it for every automation task.
#  1. a CSV trajectory (one waypoint 3 s out: boom +0.10, stick -0.15, bucket +0.10 rad from the
#     daemon's estimate) -> exit 0, "trajectory SUCCEEDED"; the plant's TRUE joints moved by the
#     commanded amounts within 0.05 rad (the uncalibrated machine file's sensor offsets cancel
#     out of a displacement);
#  2. a waypoint with the boom at 3 rad (beyond its limits, the tip out of the workspace) -> exit 1,
#     REJECTED with the daemon's reason, and no motion;
#  3. a slow trajectory with the deadman let go part way (the script stream ends) -> exit 1,
#     FAILED "teleop deadman released", and the true arm stops short of the waypoint.
# usage: trajectory_oneshot_test.sh BUILD_DIR SOURCE_DIR TELEOP_RECORDER      (77 = skipped)
set -euo pipefail
build=$1
src=$2
recorder=$3
# A private network namespace: nothing of this test leaves it (test/support/netns.sh).
. "$(dirname "$0")/../support/netns.sh"
exc_netns_enter bash "$@"
url=$EXC_UDPM_URL
tmp=$(mktemp -d -t exc_teleop_traj.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  for f in daemon sim stream one; do echo "--- $f"; tail -15 "$tmp/$f.log" 2>/dev/null || true; done
  exit 1
}
teleop=$build/src/teleop/exc-teleop
# The sensor and PLC-status timing rules widened for a shared CI host, as the rectangle test; the
# teleop timeout is the shipped one.
sed -e 's/^\(  sensor_stale_periods:\) 2.5/\1 15/' \
    -e 's/^\(  status_timeout_s:\) 0.1/\1 0.3/' \
    "$src/config/machines/ze205e.yaml" > "$tmp/machine.yaml"
"$teleop" keygen "$tmp/key" > /dev/null
op=(--lcm "$url" --key "$tmp/key" --client-id op)

"$recorder" --passive --lcm "$url" --key "$tmp/key" --out "$tmp/cmd.csv" --truth-out "$tmp/truth.csv" \
  --state-out "$tmp/state.csv" --duration 40 > "$tmp/rec.log" 2>&1 &
"$build/sim/exc-sim" --bus cannelloni:127.0.0.1:21000:21001 --duration 38 --lcm "$url" > "$tmp/sim.log" 2>&1 &
"$build/src/daemon/excavatord" --bus cannelloni:127.0.0.1:21001:21000 --lcm "$url" --key "$tmp/key" \
  --machine "$tmp/machine.yaml" --duration 36 --status-interval 1 > "$tmp/daemon.log" 2>&1 &
sleep 1.0
"$teleop" "${op[@]}" task enable > "$tmp/one.log" 2>&1 || fail "task enable"
# The deadman held, sticks centred, for 10 s; then the script ends (released samples): a few
# seconds into the third trajectory.
printf '0 j 0 0 0 0 1\n10 j 0 0 0 0 1\n' > "$tmp/hold.txt"
"$teleop" "${op[@]}" --quiet --script "$tmp/hold.txt" > "$tmp/stream.log" 2>&1 &
stream=$!
sleep 0.5

last() { tail -n 1 "$1"; }  # the newest row of a live CSV
# angles FILE: the newest row's theta1..3 (the state CSV: the daemon's estimate; truth: the plant's)
angles() { last "$1" | awk -F, '{ print $(NF-2), $(NF-1), $NF }'; }

# 1. Succeeds.
read -r e1 e2 e3 < <(angles "$tmp/state.csv")
read -r a1 a2 a3 < <(angles "$tmp/truth.csv")
awk -v a="$e1" -v b="$e2" -v c="$e3" 'BEGIN { print "t_s,theta_boom_rad,theta_stick_rad,theta_bucket_rad";
  printf "3.0,%.5f,%.5f,%.5f\n", a + 0.10, b - 0.15, c + 0.10 }' > "$tmp/move.csv"
rc=0
"$teleop" "${op[@]}" task trajectory "$tmp/move.csv" > "$tmp/one.log" 2>&1 || rc=$?
cat "$tmp/one.log"
[ "$rc" -eq 0 ] || fail "the trajectory did not succeed (exit $rc)"
grep -q "trajectory SUCCEEDED" "$tmp/one.log" || fail "no 'trajectory SUCCEEDED' printed"
sleep 0.3
read -r b1 b2 b3 < <(angles "$tmp/truth.csv")
python3 - "$a1" "$a2" "$a3" "$b1" "$b2" "$b3" <<'PY' || fail "the true joints did not make the commanded move"
import sys
a = [float(x) for x in sys.argv[1:4]]
b = [float(x) for x in sys.argv[4:7]]
want = [0.10, -0.15, 0.10]
err = [abs((b[j] - a[j]) - want[j]) for j in range(3)]
print("true move", " ".join(f"{b[j] - a[j]:+.4f}" for j in range(3)), "rad, commanded +0.10 -0.15 +0.10;",
      f"trajectory_oneshot_worst_true_move_error_rad {max(err):.4f}")
sys.exit(0 if max(err) <= 0.05 else 1)
PY

# 2. Refused by the daemon, with its reason; nothing moves.
read -r e1 e2 e3 < <(angles "$tmp/state.csv")
read -r a1 a2 a3 < <(angles "$tmp/truth.csv")
printf '2.0,3.0,%.5f,%.5f\n' "$e2" "$e3" > "$tmp/beyond.csv"
rc=0
"$teleop" "${op[@]}" task trajectory "$tmp/beyond.csv" > "$tmp/one.log" 2>&1 || rc=$?
cat "$tmp/one.log"
[ "$rc" -eq 1 ] || fail "a refused trajectory exited $rc, not 1"
grep -q "exc-teleop: trajectory REJECTED: rejected: a waypoint's bucket tip is outside the workspace" "$tmp/one.log" \
  || fail "no REJECTED with the daemon's reason"
read -r b1 b2 b3 < <(angles "$tmp/truth.csv")
python3 -c "import sys; a=[$a1,$a2,$a3]; b=[$b1,$b2,$b3]; d=max(abs(x-y) for x,y in zip(a,b)); print(f'moved {d:.4f} rad'); sys.exit(d > 0.01)" \
  || fail "the arm moved on a refused trajectory"

# 3. The deadman let go part way: FAILED with the reason, the arm stopped short.
read -r e1 e2 e3 < <(angles "$tmp/state.csv")
read -r a1 a2 a3 < <(angles "$tmp/truth.csv")
awk -v a="$e1" -v b="$e2" -v c="$e3" 'BEGIN { printf "12.0,%.5f,%.5f,%.5f\n", a, b - 0.3, c }' > "$tmp/slow.csv"
rc=0
"$teleop" "${op[@]}" task trajectory "$tmp/slow.csv" > "$tmp/one.log" 2>&1 || rc=$?
cat "$tmp/one.log"
[ "$rc" -eq 1 ] || fail "a trajectory ended by the deadman exited $rc, not 1"
grep -q "exc-teleop: trajectory FAILED: teleop deadman released" "$tmp/one.log" || fail "no FAILED with the reason"
wait "$stream" || true
sleep 0.5
read -r b1 b2 b3 < <(angles "$tmp/truth.csv")
python3 -c "import sys; d=$b2-$a2; print(f'stick moved {d:+.4f} rad of -0.3'); sys.exit(not (-0.28 < d < -0.02))" \
  || fail "the arm did not stop short of the waypoint"
echo PASS
